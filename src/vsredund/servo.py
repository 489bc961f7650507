"""The closed loop: plant → measure → feature task (e, L_s) → J_e → control law + P·Σg → plant.

Iteration k (:meth:`ServoLoop.step`): measure at the current state, compute the command; if ‖e‖ < tolerance
stop without applying it (converged); otherwise apply it for dt and go on. A :class:`ServoStop` from the
plant, a non-finite command or a diverging error stops the run safely: nothing more is sent, the plant is
halted and the reason recorded. :meth:`ServoLoop.run` drives the steps, hands each :class:`Iteration` to the
trajectory recorder (columns by name) and to the observers, and returns the :class:`Trajectory`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from vsredund.control.controller import ControlStep
from vsredund.control.secondary import Proximity, SecondaryTask
from vsredund.errors import ServoStop
from vsredund.plant import Applied, Measurement, Plant, PlantInfo
from vsredund.trajectory import Trajectory, TrajectoryRecorder
from vsredund.vision.tasks import FeatureTask

__all__ = ["Controller", "Iteration", "Outcome", "ServoLoop", "ServoObserver", "Stopped"]


class Controller(Protocol):
    """What the loop asks of a controller (:class:`vsredund.control.RedundancyController` is one): the
    command for error e and task Jacobian J = L_s·J_cam, with every intermediate quantity in the step."""

    tasks: Sequence[SecondaryTask]

    def compute(
        self,
        e: NDArray[np.float64],
        J: NDArray[np.float64],
        q: NDArray[np.float64] | None = None,
        J_cam: NDArray[np.float64] | None = None,
        proximity: Proximity | None = None,
    ) -> ControlStep: ...


class Outcome(Enum):
    CONTINUE = "continue"  # the command was applied
    CONVERGED = "converged"  # ‖e‖ < tolerance: nothing applied, the run ends
    STOPPED = "stopped"  # a safe stop (diverged, non-finite command, the plant refused): nothing applied


@dataclass(frozen=True)
class Iteration:
    """Everything iteration k produced; the recorder maps its fields to trajectory.csv columns."""

    k: int
    time_s: float
    measurement: Measurement
    error: NDArray[np.float64]  # e = s − s*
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


class ServoObserver(Protocol):
    """Watches a run from the edge (Rerun, progress). ``row`` is the iteration's trajectory row (columns as
    the trajectory's), valid only during the call."""

    def on_start(self, info: PlantInfo, columns: Sequence[str]) -> None: ...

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
    band_rho: float | None = None  # the joint-limit activation band, for the band metrics
    extra_metrics: dict[str, float] = field(default_factory=dict)  # run-level facts (e.g. taught_error_px)

    def __post_init__(self) -> None:
        self._divergence_bound = np.inf

    def step(self, k: int) -> Iteration | Stopped:
        """One iteration: measure, compute, then apply — or stop, recording why."""
        plant = self.plant
        try:
            m = plant.measure()
        except ServoStop as stop:
            return Stopped(k, f"{stop.reason} at iteration {k}")
        L = self.task.compute_jacobian(m)
        J = L if m.J_cam is None else L @ m.J_cam
        e = self.task.compute_error(m)
        step = self.controller.compute(e, J, m.q, m.J_cam, m.proximity)
        if k == 0:
            self._divergence_bound = self.divergence_factor * max(step.error_norm, 1e-3)
        time_s = k * self.dt_s

        if not np.all(np.isfinite(step.qdot)):
            reason = f"non-finite command at iteration {k}"
        elif step.error_norm < self.tolerance:
            twist = step.qdot if m.J_cam is None else m.J_cam @ step.qdot
            twists = _twists(twist, step, m.J_cam, 1.0)
            return Iteration(k, time_s, m, e, step, Outcome.CONVERGED, twists, None)
        elif step.error_norm > self._divergence_bound:
            reason = f"diverged at iteration {k} (‖e‖ = {step.error_norm:.3g})"
        else:
            try:
                applied = plant.apply(step.qdot, self.dt_s)
            except ServoStop as stop:
                reason = f"{stop.reason} at iteration {k}"
            else:
                twists = _twists(applied.twist_cam, step, m.J_cam, applied.scale)
                return Iteration(k, time_s, m, e, step, Outcome.CONTINUE, twists, applied)
        return Iteration(k, time_s, m, e, step, Outcome.STOPPED, None, None, reason)

    def run(self) -> Trajectory:
        info = self.plant.info()
        n_features = self.task.s_star.shape[0]
        rec = TrajectoryRecorder(n_features, info.joints, self.max_iterations)
        for observer in self.observers:
            observer.on_start(info, rec.columns)
        stop_reason: str | None = None
        converged = False
        fallback_count, fallback_first = 0, -1
        for k in range(self.max_iterations):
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
            if it.outcome is not Outcome.CONTINUE:
                converged = it.outcome is Outcome.CONVERGED
                stop_reason = it.stop_reason
                break

        if stop_reason is not None:
            self.plant.halt()  # zero velocity to the servos: a safe stop must not leave the last command
        events: list[str] = []
        if fallback_count:
            events.append(
                f"norm operator singular (e = 0 or e in Ker(J^T)) at {fallback_count} iteration(s), "
                f"first at {fallback_first}: classical law/projector used there"
            )
        report = self.plant.report()
        events.extend(report.events)
        if stop_reason is not None:
            events.append(f"stopped: {stop_reason}")
        traj = Trajectory(
            columns=rec.columns,
            data=rec.finish(),
            dt_s=self.dt_s,
            s_star=self.task.s_star,
            has_secondary=bool(self.controller.tasks),
            converged=converged,
            stop_reason=stop_reason,
            events=events,
            joints=info.joints,
            band_rho=self.band_rho,
            extra_metrics={**self.extra_metrics, **report.metrics},
        )
        for observer in self.observers:
            observer.on_finish(traj)
        return traj


def _twists(
    twist_total: NDArray[np.float64],
    step: ControlStep,
    J_cam: NDArray[np.float64] | None,
    scale: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Total, main and secondary camera twists of the iteration; the parts carry the saturation factor."""
    if J_cam is None:
        return twist_total, scale * step.qdot_main, scale * step.qdot_secondary
    return twist_total, scale * (J_cam @ step.qdot_main), scale * (J_cam @ step.qdot_secondary)
