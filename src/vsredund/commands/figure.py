"""`vsredund figure NAME… --out FILE.png`: run each scenario and put the runs side by side, one column each
(paper Fig. 2/3 layout, :func:`vsredund.record.plots.plot_run`). Exits 0 once the figure is written, even
when a run did not converge (its column shows how), 2 on bad input."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from vsredund.cli_util import EXIT_OK, EXIT_USAGE

ORDER = 20


def _cmd_figure(args: argparse.Namespace) -> int:
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, resolve_scenario

    out: Path = args.out
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        print(f"vsredund: error: --out {out}: expected a .png, .pdf or .svg file", file=sys.stderr)
        return EXIT_USAGE
    # Validate every scenario before running any, so a typo in the last name costs nothing.
    scenarios = [load_scenario(resolve_scenario(name)) for name in args.scenarios]
    runs = []
    for scenario in scenarios:
        t0 = time.perf_counter()
        traj = build_loop(scenario).run()
        status = (
            "converged"
            if traj.converged
            else (f"stopped ({traj.stop_reason})" if traj.stop_reason else "not converged")
        )
        print(f"{scenario.name}: {status} after {len(traj)} iterations in {(time.perf_counter() - t0) * 1e3:.0f} ms")
        runs.append((scenario.name, traj))

    from vsredund.record.plots import plot_run

    print(f"wrote {plot_run(runs, out)}")
    return EXIT_OK


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "figure",
        help="run scenarios and plot them side by side",
        description="Run each scenario and write one figure with a column per run (paper Fig. 2/3 layout).",
    )
    p.add_argument("scenarios", nargs="+", metavar="NAME", help="bundled scenario names or .toml paths")
    p.add_argument("--out", type=Path, required=True, metavar="FILE.png", help="the figure to write")
    p.set_defaults(func=_cmd_figure)
