"""`vsredund sweep SPEC.toml --out DIR [--workers N] [--scheduler tcp://HOST:PORT] [--engine numpy|compiled]`
and `vsredund sweep-report DIR [--plot FILE.png]`.

The report is a command of its own (not ``sweep report``) so that argparse checks each command's arguments
and prints each one's help exactly."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from vsredund.cli_util import EXIT_OK, check_output

ORDER = 40


def _need_sweep_extra() -> None:
    import importlib.util

    from vsredund.errors import VsredundError

    missing = [m for m in ("pyarrow", "tqdm") if importlib.util.find_spec(m) is None]
    if missing:
        raise VsredundError(f"vsredund sweep needs {' and '.join(missing)}: pip install -e '.[sweep]'")


def _cmd_sweep(args: argparse.Namespace) -> int:
    check_output("--out", args.out, folder=True)
    _need_sweep_extra()
    from vsredund.sweep.backends import Backend, DaskBackend, LocalBackend
    from vsredund.sweep.engine import select_engine
    from vsredund.sweep.execute import run_sweep
    from vsredund.sweep.spec import load_spec

    spec = load_spec(args.spec)
    engine, runner, note = select_engine(args.engine)
    if note:
        print(note, file=sys.stderr)
    backend: Backend
    if args.scheduler is not None:
        backend = DaskBackend(args.scheduler)
    else:
        backend = LocalBackend(args.workers or os.cpu_count() or 1)
    path = run_sweep(spec, args.out, backend, runner, engine=engine, progress=not args.no_progress)
    print(f"wrote {path} (summary: vsredund sweep-report {args.out})")
    return EXIT_OK


def _cmd_report(args: argparse.Namespace) -> int:
    if args.plot is not None:
        check_output("--plot", args.plot, folder=False)
    _need_sweep_extra()
    from vsredund.sweep.report import plot_report, summarise
    from vsredund.sweep.results import read_results

    rows, meta = read_results(args.results)
    print(summarise(rows, meta))
    if args.plot is not None:
        plot_report(rows, meta, args.plot)
        print(f"wrote {args.plot}")
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "sweep",
        help="run many variants of a scenario (grid x random draws) into one Parquet table",
        description="Run a sweep spec: every grid cell x every random draw, resuming what DIR already holds.",
    )
    p.add_argument("spec", type=Path, help="the sweep spec (.toml)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="results.parquet and its parts go here")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N", help="local worker processes (default: cores)")
    where.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="a running Dask scheduler")
    p.add_argument(
        "--engine",
        choices=("numpy", "compiled"),
        default=None,
        help="default: compiled (numpy where numba is missing or a scenario is not covered: arms, plug-ins)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser(
        "sweep-report",
        help="summarise a sweep's results.parquet",
        description="Convergence rates with 95%% Wilson intervals per grid cell, quantiles, stop reasons, and "
        "paired differences between cells over the same draws (exact McNemar and sign tests).",
    )
    p.add_argument("results", type=Path, metavar="DIR", help="a sweep's --out directory (or its results.parquet)")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png", help="also write a figure")
    p.set_defaults(func=_cmd_report)
