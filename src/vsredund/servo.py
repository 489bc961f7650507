"""The closed loop: plant → measure → feature task (e, L_s) → J_e → control law + P·Σg → plant.

Iteration k (:meth:`ServoLoop.step`): measure at the current state, compute the command; if ‖e‖ < tolerance
stop without applying it (converged); otherwise apply it for dt and go on. A :class:`ServoStop` from the
plant, a non-finite command, a runaway command (a camera or joint speed beyond the configured bounds, with
the likely cause in the reason) or a diverging error stops the run safely: nothing more is sent, the plant is
halted and the reason recorded. :meth:`ServoLoop.run` drives the steps, hands each :class:`Iteration` to the
trajectory recorder (columns by name) and to the observers, and returns the :class:`Trajectory`.
"""

from __future__ import annotations

import math
import sys
import traceback
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from vsredund.control.context import Context
from vsredund.control.controller import ControlStep
from vsredund.control.secondary import SecondaryTask
from vsredund.errors import PartError, ServoStop
from vsredund.metrics import RowSummary
from vsredund.plant import Applied, Measurement, Plant, PlantInfo
from vsredund.stops import (
    RunawayBounds,
    at_iteration,
    diverged_reason,
    fallback_event,
    non_finite_reason,
    runaway_reason,
    stopped_event,
)
from vsredund.trajectory import RowSink, Trajectory, TrajectoryRecorder, column_names
from vsredund.vision.tasks import FeatureTask

__all__ = [
    "Controller",
    "Iteration",
    "Outcome",
    "ServoLoop",
    "ServoObserver",
    "Stopped",
    "TaskShape",
]


class Controller(Protocol):
    """What the loop asks of a controller (:class:`vsredund.control.RedundancyController` is one): the
    command for error e and task Jacobian J = L_s·J_cam, with every intermediate quantity in the step."""

    tasks: Sequence[SecondaryTask]

    def compute(self, e: NDArray[np.float64], J: NDArray[np.float64], ctx: Context) -> ControlStep: ...


class Outcome(Enum):
    CONTINUE = "continue"  # the command was applied
    CONVERGED = "converged"  # ‖e‖ < tolerance: nothing applied, the run ends
    STOPPED = "stopped"  # a safe stop (diverged, non-finite command, the plant refused): nothing applied


class Iteration(NamedTuple):
    """Everything iteration k produced; the recorder maps its fields to trajectory.csv columns. One per
    iteration: a NamedTuple, immutable and several times cheaper to build than a frozen dataclass."""

    k: int
    time_s: float
    measurement: Measurement
    error: NDArray[np.float64]  # e = s − s*
    features: NDArray[np.float64]  # s, the main task's features (its declared names, in order)
    step: ControlStep
    outcome: Outcome
    # camera twists (total, main, secondary; m/s, rad/s) commanded (converged) or applied (continue), the
    # parts carrying the saturation factor; None when nothing would move (a stop)
    twists: tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None
    applied: Applied | None  # what the plant did, when the command was applied
    stop_reason: str | None = None


@dataclass(frozen=True)
class Stopped:
    """Iteration k could not even measure (target lost, ...): no row."""

    k: int
    stop_reason: str


class TaskShape(NamedTuple):
    """The main task's declaration, as observers get it at the start: its features' names, whether they are
    image points, and s* (k)."""

    names: tuple[str, ...]
    image_points: bool
    s_star: NDArray[np.float64]


class ServoObserver(Protocol):
    """Watches a run from the edge (Rerun, progress). ``row`` is the iteration's trajectory row (columns as
    the trajectory's), valid only during the call."""

    def on_start(self, info: PlantInfo, columns: Sequence[str], task: TaskShape) -> None: ...

    def on_iteration(self, it: Iteration, row: NDArray[np.float64]) -> None: ...

    def on_finish(self, trajectory: Trajectory) -> None: ...


@dataclass
class ServoLoop:
    plant: Plant
    controller: Controller
    task: FeatureTask
    dt_s: float
    max_iterations: int
    tolerance: float  # converged once ‖e‖ < tolerance
    divergence_factor: float = 50.0  # stop as diverged once ‖e‖ > factor × max(‖e_0‖, 1e-3)
    observers: list[ServoObserver] = field(default_factory=list)
    goal_depths_m: NDArray[np.float64] | None = None  # Z* of the goal, for the runaway guard's diagnosis
    kinematics: Any = None  # the arm's kinematics, handed to every part in the Context (None: free camera)
    # runaway guard: a command beyond these is physically absurd and stops the run (inf: no guard)
    max_command_linear_speed_mps: float = np.inf
    max_command_angular_speed_rad_s: float = np.inf
    max_command_joint_speed_rad_s: float = np.inf  # arms: any |q̇_i|

    # streamed run: the rows go to this sink as they are produced instead of staying in memory
    row_sink: RowSink | None = None

    def __post_init__(self) -> None:
        self._divergence_bound = np.inf
        self._stop_request: str | None = None
        # squared bounds, so that the per-iteration test is two dot products and no square root
        self._v2_bound = self.max_command_linear_speed_mps**2
        self._w2_bound = self.max_command_angular_speed_rad_s**2
        self._expect_shapes(self.plant.info())

    def _expect_shapes(self, info: PlantInfo) -> None:
        """The shapes the task declares (k features, L k×6) and the plant's n: checked at every iteration, so
        a plug-in returning anything else stops the run with its name instead of failing deep in the algebra
        (again at run(), which reads the task as it is then: the loop is a plain dataclass)."""
        task = self.task
        n_features = task.s_star.shape[0]
        self._e_shape, self._L_shape = (n_features,), (n_features, 6)
        self._qdot_shape = (info.n_dof,)
        # the task's declaration; a task that declares no names is numbered, and one without compute_features
        # is recorded as s = s* + e
        names = tuple(getattr(task, "names", ())) or tuple(str(i) for i in range(1, n_features + 1))
        if len(names) != n_features:
            raise PartError(
                f"feature task {type(task).__name__} declares {len(names)} names {names} for its "
                f"{n_features} features (s* has {n_features})"
            )
        self._feature_names, self._image_points = names, bool(getattr(task, "image_points", False))
        self._compute_features = getattr(task, "compute_features", None)

    def step(self, k: int) -> Iteration | Stopped:
        """One iteration: measure, compute, then apply — or stop, recording why."""
        plant = self.plant
        try:
            m = plant.measure()
        except ServoStop as stop:
            return Stopped(k, at_iteration(stop.reason, k))
        ctx = Context(m, self.kinematics, k, self.dt_s)
        task = self.task
        try:
            L = task.compute_jacobian(ctx)
            e = task.compute_error(ctx)
            s = e + task.s_star if self._compute_features is None else self._compute_features(ctx)
        except Exception as exc:  # a user's feature task: stop with its name (the traceback goes to stderr)
            return _part_failed(k, f"feature task {type(task).__name__} raised {type(exc).__name__}: {exc}", exc)
        if e.shape != self._e_shape or L.shape != self._L_shape or s.shape != self._e_shape:
            return Stopped(k, at_iteration(_shapes(task, e, L, s, self._e_shape), k))
        J = L if m.J_cam is None else L @ m.J_cam
        try:
            step = self.controller.compute(e, J, ctx)
        except np.linalg.LinAlgError as exc:  # a J with NaN: LAPACK's SVD refuses it where a weight needs J⁺
            return Stopped(k, f"non-finite task Jacobian at iteration {k} ({exc})")
        except PartError as exc:  # a secondary task raised or returned the wrong shape
            return _part_failed(k, str(exc), exc.__cause__)
        except Exception as exc:  # a user's controller
            name = type(self.controller).__name__
            return _part_failed(k, f"controller {name} raised {type(exc).__name__}: {exc}", exc)
        if step.qdot.shape != self._qdot_shape:
            shape = self._qdot_shape
            return Stopped(k, at_iteration(f"controller returned q̇ of shape {step.qdot.shape}, expected {shape}", k))
        if k == 0:
            self._divergence_bound = self.divergence_factor * max(step.error_norm, 1e-3)
        time_s = k * self.dt_s

        twist = step.qdot if m.J_cam is None else m.J_cam @ step.qdot
        vx, vy, vz, wx, wy, wz = twist.tolist()  # six floats: cheaper as Python numbers than as numpy slices
        v2, w2 = vx * vx + vy * vy + vz * vz, wx * wx + wy * wy + wz * wz
        # finite ‖v‖², ‖ω‖² imply a finite q̇ (a non-finite q̇_i makes the twist non-finite through J_cam, inf·0
        # being NaN): the component-wise test runs only when a square is not finite (NaN, inf or overflow)
        if not (math.isfinite(v2) and math.isfinite(w2)) and not np.isfinite(step.qdot).all():
            reason = non_finite_reason(k)
        elif (
            v2 > self._v2_bound
            or w2 > self._w2_bound
            or (m.J_cam is not None and float(np.abs(step.qdot).max()) > self.max_command_joint_speed_rad_s)
        ):
            reason = self.runaway_reason(k, twist, step.qdot, step.gain, m.Z, J)
        elif step.error_norm < self.tolerance:
            twists = _twists(twist, step, m.J_cam, 1.0)
            return Iteration(k, time_s, m, e, s, step, Outcome.CONVERGED, twists, None)
        elif step.error_norm > self._divergence_bound:
            reason = diverged_reason(k, step.error_norm)
        else:
            try:
                applied = plant.apply(step.qdot, self.dt_s)
            except ServoStop as stop:
                reason = at_iteration(stop.reason, k)
            else:
                twists = _twists(applied.twist_cam, step, m.J_cam, applied.scale)
                return Iteration(k, time_s, m, e, s, step, Outcome.CONTINUE, twists, applied)
        return Iteration(k, time_s, m, e, s, step, Outcome.STOPPED, None, None, reason)

    def runaway_reason(
        self,
        k: int,
        twist: NDArray[np.float64],
        qdot: NDArray[np.float64],
        gain: float,
        Z: NDArray[np.float64],
        J: NDArray[np.float64],
    ) -> str:
        """The runaway stop of iteration k against this loop's bounds (:func:`vsredund.stops.runaway_reason`);
        the compiled engine asks it too, so both engines word the stop alike."""
        return runaway_reason(
            k,
            twist,
            qdot,
            gain,
            Z,
            J,
            RunawayBounds(
                self.max_command_linear_speed_mps,
                self.max_command_angular_speed_rad_s,
                self.max_command_joint_speed_rad_s,
            ),
            self.goal_depths_m,
            self.dt_s,
        )

    def request_stop(self, why: str) -> None:
        """Ask the run to stop cleanly before its next iteration (safe from a signal handler: it only sets a
        flag, so an iteration is never cut in half)."""
        self._stop_request = why

    def run(self) -> Trajectory:
        info = self.plant.info()
        self._expect_shapes(info)
        # a part's declaration, not a loop setting: the joint-limit band that band_iterations counts
        band_rho = next((t.band_rho for t in self.controller.tasks if hasattr(t, "band_rho")), None)
        n_features = self.task.s_star.shape[0]
        sink = self.row_sink
        summary = None
        if sink is not None:  # the rows will not stay in memory: the metrics' reductions follow the chunks
            n_joints = None if info.joints is None else len(info.joints.names)
            summary = RowSummary(column_names(n_features, n_joints, info.occluder), info.joints, band_rho)
        rec = TrajectoryRecorder(n_features, info.joints, sink=sink, summary=summary, occluder=info.occluder)
        shape = TaskShape(self._feature_names, self._image_points, self.task.s_star)
        for observer in self.observers:
            observer.on_start(info, rec.columns, shape)
        stop_reason: str | None = None
        converged = interrupted = False
        fallback_count, fallback_first = 0, -1
        going_on = Outcome.CONTINUE  # an enum member costs a class look-up (~70 ns) at each read
        for k in range(self.max_iterations):
            if self._stop_request is not None:
                interrupted = True
                stop_reason = f"interrupted by {self._stop_request} before iteration {k}"
                break
            it = self.step(k)
            if isinstance(it, Stopped):
                stop_reason = it.stop_reason
                break
            if it.step.degenerate:
                fallback_count += 1
                if fallback_first < 0:
                    fallback_first = k
            row = rec.record(it)
            for observer in self.observers:
                observer.on_iteration(it, row)
            if it.outcome is not going_on:
                converged = it.outcome is Outcome.CONVERGED
                stop_reason = it.stop_reason
                break

        if stop_reason is not None:
            self.plant.halt()  # zero velocity to the servos: a safe stop must not leave the last command
        events: list[str] = []
        if fallback_count:
            events.append(fallback_event(fallback_count, fallback_first))
        report = self.plant.report()
        events.extend(report.events)
        if interrupted:
            events.append(f"interrupted: {stop_reason} ({rec.rows} iterations recorded)")
        elif stop_reason is not None:
            events.append(stopped_event(stop_reason))
        data = rec.finish()
        traj = Trajectory(
            columns=rec.columns,
            data=data,
            dt_s=self.dt_s,
            s_star=self.task.s_star,
            feature_names=self._feature_names,
            image_points=self._image_points,
            has_secondary=bool(self.controller.tasks),
            converged=converged,
            stop_reason=stop_reason,
            events=events,
            joints=info.joints,
            band_rho=band_rho,
            # the metrics each part reports: the main task's (a taught s*), then the plant's (its source's)
            extra_metrics={**_part_report(self.task), **report.metrics},
            interrupted=interrupted,
            summary=summary,
            streamed_rows=None if sink is None else rec.rows,
        )
        for observer in self.observers:
            observer.on_finish(traj)
        return traj


def _part_report(part: object) -> dict[str, float]:
    """The run-level metrics a part reports (``report()``: e.g. a taught s*'s error), {} for a part without."""
    report = getattr(part, "report", None)
    return {} if report is None else dict(report())


def _part_failed(k: int, what: str, exc: BaseException | None) -> Stopped:
    """A part raised: the run stops with its name and message as the reason; the traceback, which only the
    part's author can read, goes to stderr (outputs are still written by the caller, as for any stop)."""
    if exc is not None:
        traceback.print_exception(exc, file=sys.stderr)
    return Stopped(k, at_iteration(what, k))


def _shapes(
    task: FeatureTask, e: NDArray[np.float64], L: NDArray[np.float64], s: NDArray[np.float64], e_shape: tuple[int, ...]
) -> str:
    k = e_shape[0]
    return (
        f"feature task {type(task).__name__} returned s, e of shapes {s.shape}, {e.shape} and L of shape "
        f"{L.shape}, expected ({k},), ({k},) and ({k}, 6) (its s* has {k} features)"
    )


def _twists(
    twist_total: NDArray[np.float64],
    step: ControlStep,
    J_cam: NDArray[np.float64] | None,
    scale: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Total, main and secondary camera twists of the iteration; the parts carry the saturation factor."""
    if J_cam is None:
        if scale == 1.0:  # unsaturated, the usual case: 1.0 · x is x, no need for new arrays
            return twist_total, step.qdot_main, step.qdot_secondary
        return twist_total, scale * step.qdot_main, scale * step.qdot_secondary
    return twist_total, scale * (J_cam @ step.qdot_main), scale * (J_cam @ step.qdot_secondary)
