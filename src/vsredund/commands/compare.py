"""`vsredund compare A B ... [--plot FILE.png]`: print the metrics of runs side by side. Each argument is a
bundled scenario name or a .toml path (run now) or a saved run folder (``vsredund run NAME --out DIR``,
reopened as it was written: nothing is run again).

One column per scenario; rows: converged, iterations, final ‖e‖, min joint margin (rad), band iterations
(any joint inside its [joint_limits] activation band), min obstacle distance (m, [[obstacles]]), min
occlusion margin (px, an occluder's image to the nearest feature), secondary active iterations,
secondary share and stop reason ("-" where a metric does not apply, e.g. joint margins of the free
camera). ``--plot`` also writes the joint positions against their limits (normalised, activation band
shaded) for each run.

Exit codes: 0 every run converged; 1 some run did not converge or stopped safely; 2 bad input.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from vsredund.cli_util import EXIT_FAILED, EXIT_OK, add_run_sources, check_output, scenario_or_saved_run

ORDER = 20

ROWS = (
    ("converged", "converged"),
    ("iterations", "iterations"),
    ("final ||e||", "final_error_norm"),
    ("min joint margin [rad]", "min_joint_margin"),
    ("band iterations", "band_iterations"),
    ("min obstacle distance [m]", "min_obstacle_distance"),
    ("min occlusion margin [px]", "min_occlusion_margin_px"),
    ("secondary active it.", "secondary_active_iterations"),
    ("secondary share", "secondary_share"),
    ("stop reason", "stop_reason"),
)


def _cell(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def comparison_table(results: list[tuple[str, dict[str, Any]]]) -> str:
    """A plain-text table, one column per (name, metrics)."""
    from vsredund.check import format_table  # the check command's table layout, shared

    header = ["metric", *(name for name, _ in results)]
    body = [[label, *(_cell(m.get(key)) for _, m in results)] for label, key in ROWS]
    return format_table(body, header)


def _cmd_compare(args: argparse.Namespace) -> int:
    from vsredund.api import Result
    from vsredund.build import build_loop
    from vsredund.metrics import compute_metrics

    if args.plot is not None:
        check_output("--plot", args.plot, folder=False)
    sources = [scenario_or_saved_run(s) for s in args.scenarios]  # all validated (and read) before any run
    runs, results = [], []
    for source in sources:
        if isinstance(source, Result):
            name, traj, metrics = source.scenario.name, source.trajectory, source.metrics
        else:
            name, traj = source.name, build_loop(source).run()
            metrics = compute_metrics(traj)
        runs.append((name, traj))
        results.append((name, metrics))
    print(comparison_table(results))
    if args.plot is not None:
        from vsredund.record.joint_plots import plot_joint_limits

        print(f"wrote {plot_joint_limits(runs, args.plot)}")
    return EXIT_OK if all(m["converged"] for _, m in results) else EXIT_FAILED


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "compare",
        help="run scenarios (or reopen saved runs) and print their metrics side by side",
        description=(
            "Print a side-by-side table of the metrics of runs (converged, iterations, final ||e||, min joint "
            "margin, band iterations, secondary activity, stop reason): scenarios are run, saved run folders "
            "(vsredund run NAME --out DIR) are read back without running. Exit 0 if every run converged, 1 "
            "otherwise, 2 on bad input."
        ),
    )
    add_run_sources(p)
    p.add_argument(
        "--plot",
        type=Path,
        default=None,
        metavar="FILE.png",
        help="also write the joint positions against their limits (normalised, activation band shaded)",
    )
    p.set_defaults(func=_cmd_compare)
