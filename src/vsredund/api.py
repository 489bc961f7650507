"""The Python API: load or build a scenario, run it, get the trajectory, metrics and status back.

    import vsredund
    result = vsredund.run("paper-case2b")                    # a bundled name, a path, or a Scenario
    result.status, result.metrics["iterations"], result.trajectory["error_norm"]
    faster = vsredund.load("paper-case2b").with_(controller={"gain": 0.8})
    vsredund.run(faster, secondary_tasks=[MyTask()], observers=[MyProgress()])
    vsredund.load_result("out/paper-case2b")                # a saved run folder, read back without running

Your own scheme plugs in through the same contracts the built-in parts implement: a secondary task
(:class:`vsredund.control.SecondaryTask`: ``joint_velocity(ctx)``), a feature task
(:class:`vsredund.vision.FeatureTask`: ``compute_error(m)`` / ``compute_jacobian(m)``) or a whole controller
(:class:`vsredund.servo.Controller`: ``compute(e, J, q, J_cam)`` → ``ControlStep``, e.g. your own law or
projector). Pass instances to :func:`run`, or name a factory in the scenario file by import path
(``[secondary] tasks = ["mypkg.tasks:KeepLevel"]``, ``[controller] feature_task = "..."``,
``[controller] custom = "..."``): see :mod:`vsredund.plugins`.
"""

from __future__ import annotations

import shutil
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

from vsredund.build import ControllerFactory, Parts, build_loop
from vsredund.config import Scenario, load_scenario, resolve_scenario
from vsredund.control.secondary import SecondaryTask
from vsredund.metrics import compute_metrics
from vsredund.provenance import provenance
from vsredund.servo import Controller, ServoLoop, ServoObserver
from vsredund.trajectory import Trajectory
from vsredund.vision.tasks import FeatureTask

__all__ = ["ENGINES", "Result", "Status", "load", "load_result", "run"]

ENGINES = ("numpy", "compiled")


class Status(StrEnum):
    CONVERGED = "converged"
    NOT_CONVERGED = "not converged"  # the iteration budget ran out
    STOPPED = "stopped"  # a safe stop; Result.stop_reason says why
    INTERRUPTED = "interrupted"  # stopped on request (SIGINT / SIGTERM), the rows done until then kept


@dataclass(frozen=True)
class Result:
    scenario: Scenario
    trajectory: Trajectory
    metrics: dict[str, Any] = field(repr=False)
    # metrics.json's "provenance" key: scenario source and hash, resolved config, versions (not a metric)
    provenance: dict[str, Any] = field(repr=False, default_factory=dict)
    streamed_to: Path | None = None  # the trajectory.csv a streamed run (run(..., out=DIR)) wrote

    @property
    def status(self) -> Status:
        if self.trajectory.converged:
            return Status.CONVERGED
        if self.trajectory.interrupted:
            return Status.INTERRUPTED
        return Status.STOPPED if self.trajectory.stop_reason is not None else Status.NOT_CONVERGED

    @property
    def stop_reason(self) -> str | None:
        return self.trajectory.stop_reason

    def write(self, out_dir: Path | str) -> list[Path]:
        """metrics.json (with the provenance) and trajectory.csv in `out_dir` (created); a streamed run's
        trajectory.csv is already on disk and is copied only if `out_dir` is another folder. An earlier run's
        files there are replaced or removed (figure.png): the folder holds this run only."""
        from vsredund.record.files import (
            METRICS_FILE,
            PROVENANCE_KEY,
            TRAJECTORY_FILE,
            TRAJECTORY_INFO_KEY,
            clear_run_files,
            trajectory_info,
            write_metrics,
            write_run,
        )

        out_dir = Path(out_dir)
        metrics = {**self.metrics, TRAJECTORY_INFO_KEY: trajectory_info(self.trajectory)}
        if self.provenance:
            metrics[PROVENANCE_KEY] = self.provenance
        if self.streamed_to is None:
            return write_run(out_dir, self.trajectory, metrics)
        out_dir.mkdir(parents=True, exist_ok=True)
        clear_run_files(out_dir, keep=(TRAJECTORY_FILE, METRICS_FILE))
        csv_path = out_dir / TRAJECTORY_FILE
        if csv_path.resolve() != self.streamed_to.resolve():
            shutil.copyfile(self.streamed_to, csv_path)
        return [csv_path, write_metrics(out_dir, metrics)]


def load(scenario: str | Path) -> Scenario:
    """A bundled scenario by name, or a scenario file by path, validated."""
    return load_scenario(resolve_scenario(str(scenario)))


def load_result(out_dir: Path | str) -> Result:
    """The :class:`Result` of a run saved in `out_dir` (``vsredund run NAME --out DIR``, or
    :meth:`Result.write`), without running it again: the metrics, status, stop reason and events of
    metrics.json, every row of trajectory.csv (exact: the file holds full float64 precision), and the scenario
    rebuilt from the resolved config metrics.json records (``scenario.path`` is None: the file it came from
    may have changed since; ``provenance["source"]`` says where it was). A folder that is not a run's, or one
    written by a vsredund without metrics.json's ``trajectory_info``, raises a VsredundError saying so."""
    from vsredund.config import ConfigError
    from vsredund.errors import ScenarioError
    from vsredund.record.files import METRICS_FILE, RunFolderError, read_run

    out_dir = Path(out_dir)
    if not out_dir.is_dir():
        raise RunFolderError(f"{out_dir}: no such folder (a run folder holds metrics.json and trajectory.csv)")
    metrics, prov, trajectory = read_run(out_dir)
    try:
        scenario = Scenario.from_mapping(prov["config"])
    except KeyError:
        raise RunFolderError(f"{out_dir / METRICS_FILE}: no provenance config to rebuild the scenario from") from None
    except ConfigError as exc:
        raise ScenarioError(f"{out_dir / METRICS_FILE}: the recorded config: {exc}") from None
    return Result(scenario, trajectory, metrics, prov, None)


def run(
    scenario: str | Path | Scenario,
    *,
    observers: Sequence[ServoObserver] = (),
    secondary_tasks: Sequence[SecondaryTask] = (),
    feature_task: FeatureTask | None = None,
    controller: Controller | ControllerFactory | None = None,
    engine: str = "numpy",
    out: Path | str | None = None,
    on_loop: Callable[[ServoLoop], None] | None = None,
) -> Result:
    """Run one scenario to its end; extra secondary tasks are summed with the scenario's (P·Σg), a feature
    task or a controller replaces the built-in one (composed by :func:`vsredund.build.build_loop`: a controller
    instance is refused where there are secondary tasks it would not get; give a factory ``(scenario, tasks) ->
    Controller`` then). ``engine="compiled"`` runs a free-camera scenario through
    the numba kernel (held to the numpy reference to 1e-12); what it does not cover runs on numpy, with a
    one-line notice on stderr. With `out`, an earlier run's files there (a folder with a metrics.json: its
    trajectory.csv, metrics.json and figure.png) are removed first, then the rows are streamed to
    out/trajectory.csv as they are produced (memory flat in the number of iterations;
    ``result.trajectory.data`` then holds only the last row) and :meth:`Result.write` adds metrics.json.
    `on_loop` gets the built loop before the run (e.g. to call :meth:`ServoLoop.request_stop` from a signal
    handler)."""
    sc = scenario if isinstance(scenario, Scenario) else load(scenario)
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if out is not None and Path(out).is_dir():
        from vsredund.record.files import clear_run_files

        clear_run_files(Path(out))  # an earlier run's files go now: an interrupted run leaves no mix of two
    if engine == "compiled":
        from vsredund.kernel import free_camera_run, run_free_camera_compiled, unsupported

        extras = Parts(observers, secondary_tasks, feature_task, controller).any
        reason = "observers and your own parts run on the numpy reference" if extras else unsupported(sc)
        if reason is None:  # milliseconds: not streamed (out is written by Result.write) nor interruptible
            trajectory = run_free_camera_compiled(free_camera_run(sc))
            return Result(sc, trajectory, compute_metrics(trajectory), provenance(sc), None)
        print(f"vsredund: the compiled engine does not run this: {reason}; numpy is used", file=sys.stderr)
    sink = None
    if out is not None:
        from vsredund.record.files import TRAJECTORY_FILE, TrajectoryCsvStream

        sink = TrajectoryCsvStream(Path(out) / TRAJECTORY_FILE)  # opens its file when the run starts
    loop = build_loop(sc, Parts(observers, secondary_tasks, feature_task, controller, sink))
    if out is not None:  # after the build: a scenario refused there leaves nothing behind
        Path(out).mkdir(parents=True, exist_ok=True)
    if on_loop is not None:
        on_loop(loop)
    trajectory = loop.run()
    if sink is not None:
        sink.close()
    return Result(sc, trajectory, compute_metrics(trajectory), provenance(sc), None if sink is None else sink.path)
