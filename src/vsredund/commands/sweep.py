"""`vsredund sweep NAME|SPEC.toml --out DIR [--runs N] [--workers N | --scheduler tcp://HOST:PORT]
[--engine numpy|compiled] [--no-progress]` and `vsredund sweep-report DIR [--plot FILE.png]`.

The report is a command of its own (not ``sweep report``) so that argparse checks each command's arguments
and prints each one's help exactly."""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import sys
from pathlib import Path
from types import FrameType

from vsredund.cli_util import EXIT_OK, check_output, exit_interrupted

ORDER = 40


def _cmd_sweep(args: argparse.Namespace) -> int:
    check_output("--out", args.out, folder=True)
    from vsredund.sweep.backends import Backend, DaskBackend, LocalBackend
    from vsredund.sweep.engine import select_engine
    from vsredund.sweep.execute import run_sweep
    from vsredund.sweep.spec import load_spec

    spec = load_spec(args.spec, runs=args.runs)
    engine, runner, note = select_engine(args.engine)
    if note:
        print(note, file=sys.stderr)
    backend: Backend
    if args.scheduler is not None:
        backend = DaskBackend(args.scheduler)
    else:
        backend = LocalBackend(args.workers or os.cpu_count() or 1)
    received: list[int] = []

    def on_sigterm(signum: int, _frame: FrameType | None) -> None:  # stop as Ctrl-C does: parts flushed
        received.append(signum)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_sigterm)
    try:
        path = run_sweep(spec, args.out, backend, runner, engine=engine, progress=not args.no_progress)
    except KeyboardInterrupt:
        print(_interrupted(args), file=sys.stderr)
        return exit_interrupted(received[0] if received else signal.SIGINT)
    finally:
        signal.signal(signal.SIGTERM, previous)
    print(f"wrote {path} (summary: vsredund sweep-report {args.out})")
    return EXIT_OK


def _interrupted(args: argparse.Namespace) -> str:
    """What an interrupted sweep leaves, and the command that resumes it: the same one."""
    from vsredund.sweep.results import PARTS_DIR, read_outcomes

    done = len(read_outcomes(args.out))
    words = ["vsredund", "sweep", args.spec, "--out", str(args.out)]
    for option, value in (("--runs", args.runs), ("--workers", args.workers), ("--scheduler", args.scheduler)):
        if value is not None:
            words += [option, str(value)]
    if args.engine is not None:
        words += ["--engine", args.engine]
    if args.no_progress:
        words.append("--no-progress")
    saved = f"{done} finished run(s) are saved in {args.out / PARTS_DIR}" if done else "no run had finished"
    return (
        f"vsredund sweep: interrupted; {saved}. The same command resumes the sweep, running only what is "
        f"missing:\n  {shlex.join(words)}"
    )


def _cmd_report(args: argparse.Namespace) -> int:
    if args.plot is not None:
        check_output("--plot", args.plot, folder=False)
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
        description="Run a sweep spec: every grid cell x every random draw, resuming what DIR already holds. "
        "Interrupted (Ctrl-C, SIGTERM: exit 130 / 143), it keeps the finished runs, and the same command resumes.",
    )
    p.add_argument(
        "spec",
        metavar="NAME|SPEC.toml",
        help="a bundled sweep's name (`vsredund list` shows them) or a path to a sweep spec (.toml)",
    )
    p.add_argument("--out", type=Path, required=True, metavar="DIR", help="results.parquet and its parts go here")
    p.add_argument(
        "--runs",
        type=int,
        default=None,
        metavar="N",
        help="draws per grid cell instead of the spec's runs (the first N draws of the same sweep: a few preview it)",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N", help="local worker processes (default: cores)")
    where.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT", help="a running Dask scheduler")
    p.add_argument(
        "--engine",
        choices=("numpy", "compiled"),
        default=None,
        help="default: compiled (numpy where numba is missing or a scenario is not covered: arms, plug-ins)",
    )
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress on stderr (by default: a bar on a terminal, else a periodic plain line)",
    )
    p.set_defaults(func=_cmd_sweep)

    p = sub.add_parser(
        "sweep-report",
        help="summarise a sweep's results.parquet",
        description="Convergence rates with 95% Wilson intervals per grid cell, quantiles, stop reasons, and "
        "paired differences between cells over the same draws (exact McNemar and sign tests).",
    )
    p.add_argument("results", type=Path, metavar="DIR", help="a sweep's --out directory (or its results.parquet)")
    p.add_argument("--plot", type=Path, default=None, metavar="FILE.png", help="also write a figure")
    p.set_defaults(func=_cmd_report)
