"""`vsredund figure NAME|PATH|DIR… --out FILE.png`: put runs side by side, one column each (paper Fig. 2/3
layout, :func:`vsredund.record.plots.plot_run`). A scenario (bundled name or .toml path) is run; a saved run
folder (``vsredund run NAME --out DIR``) is read back without running (it keeps no wrist images: a rendered
run's column shows none). The figure is written in every case (a run that did not converge shows how in its
column); the exit code is that of `run` and `compare`: 0 every run converged, 1 some run did not converge or
stopped, 2 bad input."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from vsredund.cli_util import EXIT_FAILED, EXIT_OK, EXIT_USAGE, add_run_sources, check_output, scenario_or_saved_run

ORDER = 20


def _cmd_figure(args: argparse.Namespace) -> int:
    from vsredund.api import Result
    from vsredund.build import build_loop

    out: Path = args.out
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        print(f"vsredund: error: --out {out}: expected a .png, .pdf or .svg file", file=sys.stderr)
        return EXIT_USAGE
    check_output("--out", out, folder=False)
    # Validate every scenario (and read every saved run) before running any: a typo in the last costs nothing.
    sources = [scenario_or_saved_run(ref) for ref in args.scenarios]
    from vsredund.record.snapshots import WristSnapshots

    runs, snapshots = [], []
    for ref, source in zip(args.scenarios, sources, strict=True):
        t0 = time.perf_counter()
        if isinstance(source, Result):
            name, traj, images, how = source.scenario.name, source.trajectory, [], f"read from {ref}"
        else:
            loop = build_loop(source)
            kept = WristSnapshots()  # wrist images (rendered runs only): three at most
            loop.observers.append(kept)
            name, traj = source.name, loop.run()
            images, how = kept.images(), f"in {(time.perf_counter() - t0) * 1e3:.0f} ms"
        status = (
            "converged"
            if traj.converged
            else (f"stopped ({traj.stop_reason})" if traj.stop_reason else "not converged")
        )
        print(f"{name}: {status} after {len(traj)} iterations {how}")
        runs.append((name, traj))
        snapshots.append(images)

    from vsredund.record.plots import plot_run

    print(f"wrote {plot_run(runs, out, snapshots)}")
    return EXIT_OK if all(traj.converged for _, traj in runs) else EXIT_FAILED


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "figure",
        help="run scenarios (or reopen saved runs) and plot them side by side",
        description=(
            "Write one figure with a column per run (paper Fig. 2/3 layout): scenarios are run, saved run folders "
            "(vsredund run NAME --out DIR) are read back without running (they keep no wrist images). Exit 0 if "
            "every run converged, 1 otherwise (the figure is written either way), 2 on bad input."
        ),
    )
    add_run_sources(p)
    p.add_argument("--out", type=Path, required=True, metavar="FILE.png", help="the figure to write")
    p.set_defaults(func=_cmd_figure)
