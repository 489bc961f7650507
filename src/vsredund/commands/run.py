"""`vsredund list` and `vsredund run NAME|PATH [--out DIR] [--plot] [--engine numpy|compiled]
[--rerun FILE | --spawn | --connect ADDR | --serve [--port N]]`."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from vsredund.cli_util import EXIT_FAILED, EXIT_OK, EXIT_USAGE, check_output, exit_interrupted, stop_on_signals

if TYPE_CHECKING:
    from vsredund.servo import ServoLoop, ServoObserver

ORDER = 0


def _cmd_list(args: argparse.Namespace) -> int:
    import tomllib

    from vsredund.config import load_scenario, scenario_paths
    from vsredund.resources import bundled_sweep_paths

    paths = scenario_paths()
    sweeps = bundled_sweep_paths()
    width = max((len(n) for n in [*paths, *sweeps]), default=0)
    for name, path in paths.items():
        scenario = load_scenario(path)
        print(f"{name:<{width}}  {scenario.plant:<11}  {scenario.description}")
    if sweeps:
        print("\nsweeps (vsredund sweep NAME --out DIR):")
        for name, path in sweeps.items():
            description = tomllib.loads(path.read_text(encoding="utf-8")).get("description", "")
            print(f"{name:<{width}}  {'sweep':<11}  {description}")
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    from vsredund.api import Status, load, run

    if args.serve:  # the same command, streaming to a web viewer on 127.0.0.1 that outlives the run
        from vsredund.record.rerun_web import WebAddresses, serve_live

        return serve_live(
            lambda url: _cmd_run(argparse.Namespace(**{**vars(args), "serve": False, "connect": url})),
            WebAddresses(args.port),
        )
    if args.plot and args.out is None:
        print("vsredund: error: --plot needs --out DIR", file=sys.stderr)
        return EXIT_USAGE
    # before any work: a bad output path must not cost a whole run
    if args.out is not None:
        check_output("--out", args.out, folder=True)
    if args.rerun is not None:
        check_output("--rerun", args.rerun, folder=False)
    scenario = load(args.scenario)
    from vsredund.record.progress import ProgressLine

    observers: list[ServoObserver] = list(ProgressLine.if_terminal(scenario.max_iterations))
    if args.rerun is not None or args.spawn or args.connect is not None:
        from vsredund.record.rerun import RerunObserver

        observers.append(RerunObserver.for_run(scenario, rrd_path=args.rerun, spawn=args.spawn, connect=args.connect))
    stopper = _Stopper()
    t0 = time.perf_counter()
    with stop_on_signals(stopper.request_stop) as signals:
        result = run(scenario, observers=observers, engine=args.engine, out=args.out, on_loop=stopper.attach)
    elapsed = time.perf_counter() - t0
    traj, metrics, status = result.trajectory, result.metrics, result.status.value
    print(
        f"{scenario.name}: {status} after {metrics['iterations']} iterations "
        f"(final ||e|| = {_fmt(metrics['final_error_norm'])}, "
        f"secondary active {metrics['secondary_active_iterations']} it., "
        f"share {metrics['secondary_share']:.3f}) in {elapsed * 1e3:.1f} ms"
    )
    for event in metrics["events"]:
        print(f"  event: {event}")
    if args.out is not None:
        written = result.write(args.out)
        if args.plot:
            from vsredund.record.files import FIGURE_FILE, read_trajectory_csv
            from vsredund.record.plots import plot_run

            # the run was streamed: the figure reads its rows back from the file
            columns, data = read_trajectory_csv(written[0])
            whole = dataclasses.replace(traj, columns=columns, data=data, streamed_rows=None, summary=None)
            written.append(plot_run([(scenario.name, whole)], args.out / FIGURE_FILE))
        for path in written:
            print(f"  wrote {path}")
    if args.rerun is not None:
        print(f"  wrote {args.rerun} (open it with: vsredund replay {args.rerun})")
    if signals:
        return exit_interrupted(signals[0])
    return EXIT_OK if result.status is Status.CONVERGED else EXIT_FAILED


class _Stopper:
    """Passes a stop request from a signal handler to the loop, also when it arrives before the loop exists."""

    def __init__(self) -> None:
        self.loop: ServoLoop | None = None
        self.pending: str | None = None

    def attach(self, loop: ServoLoop) -> None:
        self.loop = loop
        if self.pending is not None:
            loop.request_stop(self.pending)

    def request_stop(self, why: str) -> None:
        self.pending = why
        if self.loop is not None:
            self.loop.request_stop(why)


def _fmt(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "list",
        help="list the bundled scenarios and sweeps",
        description="List the bundled scenarios (name, plant and a one-line description), then the bundled sweeps.",
    )
    p.set_defaults(func=_cmd_list)

    p = sub.add_parser(
        "run",
        help="run one scenario",
        description=(
            "Run one scenario and print a summary. Exit 0 converged, 1 not converged or stopped safely, 2 bad "
            "input (checked before the run, --out included), 130 / 143 interrupted by SIGINT / SIGTERM (the "
            "iterations done are written). A progress line is shown on stderr when it is a terminal."
        ),
    )
    p.add_argument(
        "scenario",
        help="a bundled scenario name or a path to a .toml file (a folder never shadows a bundled name); the "
        "run is called by the file's name key, else its stem",
    )
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        metavar="DIR",
        help="write metrics.json and trajectory.csv (rows streamed) here; when DIR holds an earlier run (a "
        "metrics.json), its trajectory.csv, metrics.json and figure.png are removed first (DIR holds this run "
        "only; other files are left alone); `vsredund compare` and `figure` reopen DIR without re-running",
    )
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
    viewer.add_argument("--serve", action="store_true", help="stream to a web viewer served on 127.0.0.1 (--port)")
    p.add_argument("--port", type=int, default=9090, metavar="N", help="--serve: HTTP port, gRPC on N+1 (9090)")
    p.set_defaults(func=_cmd_run)
