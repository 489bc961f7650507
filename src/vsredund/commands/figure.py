"""`vsredund figure NAME… --out FILE.png`: run each scenario and put the runs side by side, one column each
(paper Fig. 2/3 layout, :func:`vsredund.record.plots.plot_run`). The figure is written in every case (a
run that did not converge shows how in its column); the exit code is that of `run` and `compare`: 0 every
run converged, 1 some run did not converge or stopped, 2 bad input."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from vsredund.cli_util import EXIT_FAILED, EXIT_OK, EXIT_USAGE, check_output

ORDER = 20


def _cmd_figure(args: argparse.Namespace) -> int:
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario

    out: Path = args.out
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        print(f"vsredund: error: --out {out}: expected a .png, .pdf or .svg file", file=sys.stderr)
        return EXIT_USAGE
    check_output("--out", out, folder=False)
    # Validate every scenario before running any, so a typo in the last name costs nothing.
    scenarios = [load_scenario(resolve_scenario(name)) for name in args.scenarios]
    from vsredund.record.snapshots import WristSnapshots

    runs, snapshots = [], []
    for scenario in scenarios:
        t0 = time.perf_counter()
        loop = build_loop(scenario)
        kept = WristSnapshots()  # wrist images (rendered runs only): three at most
        loop.observers.append(kept)
        traj = loop.run()
        snapshots.append(kept.images())
        status = (
            "converged"
            if traj.converged
            else (f"stopped ({traj.stop_reason})" if traj.stop_reason else "not converged")
        )
        elapsed_ms = (time.perf_counter() - t0) * 1e3
        print(f"{scenario.run_name}: {status} after {len(traj)} iterations in {elapsed_ms:.0f} ms")
        runs.append((scenario.run_name, traj))

    from vsredund.record.plots import plot_run

    print(f"wrote {plot_run(runs, out, snapshots)}")
    return EXIT_OK if all(traj.converged for _, traj in runs) else EXIT_FAILED


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "figure",
        help="run scenarios and plot them side by side",
        description=(
            "Run each scenario and write one figure with a column per run (paper Fig. 2/3 layout). Exit 0 if "
            "every run converged, 1 otherwise (the figure is written either way), 2 on bad input."
        ),
    )
    p.add_argument("scenarios", nargs="+", metavar="NAME", help="bundled scenario names or .toml paths")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.png", help="the figure to write")
    p.set_defaults(func=_cmd_figure)
