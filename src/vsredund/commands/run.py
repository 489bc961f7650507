"""`vsredund list` and `vsredund run NAME|PATH [--out DIR] [--plot] [--engine numpy|compiled]
[--rerun FILE | --spawn | --connect ADDR]`."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from vsredund.cli_util import EXIT_FAILED, EXIT_OK, EXIT_USAGE

ORDER = 0


def _cmd_list(args: argparse.Namespace) -> int:
    from vsredund.scenario import load_scenario, scenario_paths

    paths = scenario_paths()
    width = max((len(n) for n in paths), default=0)
    for name, path in paths.items():
        scenario = load_scenario(path)
        print(f"{name:<{width}}  {scenario.plant:<11}  {scenario.description}")
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    from vsredund.build import build_loop
    from vsredund.metrics import compute_metrics
    from vsredund.scenario import load_scenario, resolve_scenario

    if args.plot and args.out is None:
        print("vsredund: error: --plot needs --out DIR", file=sys.stderr)
        return EXIT_USAGE
    scenario = load_scenario(resolve_scenario(args.scenario))
    loop = build_loop(scenario)
    recording = None
    if args.rerun is not None or args.spawn or args.connect is not None:
        from vsredund.record.rerun_log import RerunObserver

        recording = RerunObserver.for_run(scenario, loop, rrd_path=args.rerun, spawn=args.spawn, connect=args.connect)
        loop.observer = recording
    t0 = time.perf_counter()
    if args.engine == "compiled" and scenario.plant == "free-camera" and recording is None:
        from vsredund.kernel import free_camera_run, run_free_camera_compiled

        traj = run_free_camera_compiled(free_camera_run(scenario))
    else:
        if args.engine == "compiled":
            print("vsredund: --engine compiled covers free-camera runs without a viewer: numpy used", file=sys.stderr)
        traj = loop.run()
    elapsed = time.perf_counter() - t0
    metrics = compute_metrics(traj)
    status = "converged" if traj.converged else ("stopped" if traj.stop_reason else "not converged")
    print(
        f"{scenario.name}: {status} after {metrics['iterations']} iterations "
        f"(final ||e|| = {_fmt(metrics['final_error_norm'])}, "
        f"secondary active {metrics['secondary_active_iterations']} it., "
        f"share {metrics['secondary_share']:.3f}) in {elapsed * 1e3:.1f} ms"
    )
    for event in metrics["events"]:
        print(f"  event: {event}")
    if args.out is not None:
        from vsredund.record.files import write_run

        written = write_run(args.out, traj, metrics)
        if args.plot:
            from vsredund.record.plots import plot_run

            written.append(plot_run([(scenario.name, traj)], args.out / "figure.png"))
        for path in written:
            print(f"  wrote {path}")
    if args.rerun is not None:
        print(f"  wrote {args.rerun} (open it with: vsredund replay {args.rerun})")
    return EXIT_OK if traj.converged else EXIT_FAILED


def _fmt(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("list", help="list the bundled scenarios")
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser("run", help="run one scenario", description="Run one scenario and print a summary.")
    p.add_argument("scenario", help="a bundled scenario name or a path to a .toml file")
    p.add_argument("--out", type=Path, default=None, help="write metrics.json and trajectory.csv here")
    p.add_argument("--plot", action="store_true", help="also write figure.png (paper Fig. 2/3 layout) in --out")
    p.add_argument(
        "--engine",
        choices=("numpy", "compiled"),
        default="numpy",
        help="numpy: the reference implementation; compiled: the numba kernel (free camera)",
    )
    viewer = p.add_mutually_exclusive_group()
    viewer.add_argument("--rerun", type=Path, default=None, metavar="FILE.rrd", help="record to a Rerun file")
    viewer.add_argument("--spawn", action="store_true", help="stream to a newly spawned Rerun viewer")
    viewer.add_argument("--connect", default=None, metavar="ADDR", help="stream to a running Rerun viewer")
    p.set_defaults(func=_cmd_run)
