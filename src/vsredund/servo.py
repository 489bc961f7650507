"""The closed loop: plant → measure → features → J_e → control law + P·g → plant, one row per iteration.

Iteration k: measure s at the current state, compute the command, log row k; if ‖e‖ < tolerance stop
without applying it (converged); otherwise apply it for dt and go on. Any :class:`ServoStop` from the
plant, a non-finite command or a diverging error stops the run safely: nothing more is sent, and the
reason is recorded (the run's outputs are still written by the caller).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from vsredund.control.controller import ControlStep, RedundancyController
from vsredund.errors import ServoStop
from vsredund.plant import Measurement, Plant
from vsredund.trajectory import Trajectory, TrajectoryRecorder, column_names
from vsredund.vision.features import DepthMode, feature_jacobian, interaction_matrix


class ServoObserver(Protocol):
    """Watches a run from the edge (Rerun, progress bars). Called once per iteration after the row is
    complete; `row` is a view into the trajectory (columns as :func:`column_names`), valid only during the call."""

    def on_iteration(self, k: int, measurement: Measurement, step: ControlStep, row: NDArray[np.float64]) -> None: ...

    def on_finish(self, trajectory: Trajectory) -> None: ...


@dataclass
class ServoLoop:
    plant: Plant
    controller: RedundancyController
    s_star: NDArray[np.float64]  # desired features (2N)
    Z_star: NDArray[np.float64]  # desired depths (N, m), for the "desired" and "mean" interaction matrices
    depth_mode: DepthMode
    dt_s: float
    max_iterations: int
    tolerance: float  # converged once ‖e‖ < tolerance
    divergence_factor: float = 50.0  # stop as diverged once ‖e‖ > factor × max(‖e_0‖, 1e-3)
    joint_names: tuple[str, ...] | None = None
    q_min: NDArray[np.float64] | None = None
    q_max: NDArray[np.float64] | None = None
    qdot_max: NDArray[np.float64] | None = None
    observer: ServoObserver | None = None
    extras: dict[str, object] = field(default_factory=dict)  # run-level facts for the metrics (e.g. ρ)

    def run(self) -> Trajectory:
        plant, controller = self.plant, self.controller
        k_features = self.s_star.shape[0]
        n = plant.n_dof
        is_arm = self.joint_names is not None
        columns = column_names(k_features, n if is_arm else None)
        rec = TrajectoryRecorder(columns, self.max_iterations)
        # Column slots resolved once: the loop writes by integer index only.
        c_scalar = rec.slot("iteration")
        slots = (rec.slot("vx"), rec.slot("main_vx"), rec.slot("sec_vx"))
        c_e, c_s = rec.slot("e0"), rec.slot("s0")
        c_sat = rec.slot("saturation_scale")
        c_q = rec.slot("q_1") if is_arm else 0
        c_qdot = rec.slot("qdot_1") if is_arm else 0
        L_star = interaction_matrix(self.s_star, self.Z_star)
        has_secondary = bool(controller.tasks)

        events: list[str] = []
        stop_reason: str | None = None
        converged = False
        fallback_count, fallback_first = 0, -1
        divergence_bound = np.inf

        for k in range(self.max_iterations):
            try:
                m = plant.measure()
            except ServoStop as stop:
                stop_reason = f"{stop.reason} at iteration {k}"
                break
            L = feature_jacobian(self.depth_mode, m.s, m.Z, L_star)
            J = L if m.J_cam is None else L @ m.J_cam
            e = m.s - self.s_star
            step = controller.compute(e, J, m.q, m.J_cam)
            if step.degenerate:
                fallback_count += 1
                if fallback_first < 0:
                    fallback_first = k
            if k == 0:
                divergence_bound = self.divergence_factor * max(step.error_norm, 1e-3)

            row = rec.row()
            row[c_scalar : c_scalar + 10] = (
                k,
                k * self.dt_s,
                step.error_norm,
                step.switch_weight,
                step.law_weight,
                step.projector_weight,
                step.gain,
                float(step.degenerate),
                _secondary_ratio(step.qdot_secondary, step.g),
                1.0,
            )
            row[c_e : c_e + k_features] = e
            row[c_s : c_s + k_features] = m.s
            if is_arm and m.q is not None:
                row[c_q : c_q + n] = m.q

            stop_here = True
            if not np.all(np.isfinite(step.qdot)):
                stop_reason = f"non-finite command at iteration {k}"
                row[c_sat] = 0.0  # nothing was applied
            elif step.error_norm < self.tolerance:
                converged = True
                twist = step.qdot if m.J_cam is None else m.J_cam @ step.qdot
                _log_twists(row, slots, twist, step.qdot_main, step.qdot_secondary, m.J_cam, 1.0)
            elif step.error_norm > divergence_bound:
                stop_reason = f"diverged at iteration {k} (‖e‖ = {step.error_norm:.3g})"
                row[c_sat] = 0.0
            else:
                try:
                    applied = plant.apply(step.qdot, self.dt_s)
                except ServoStop as stop:
                    stop_reason = f"{stop.reason} at iteration {k}"
                    row[c_sat] = 0.0
                else:
                    stop_here = False
                    row[c_sat] = applied.scale
                    _log_twists(
                        row, slots, applied.twist_cam, step.qdot_main, step.qdot_secondary, m.J_cam, applied.scale
                    )
                    if is_arm:
                        row[c_qdot : c_qdot + n] = applied.qdot
            if self.observer is not None:
                self.observer.on_iteration(k, m, step, row)
            if stop_here:
                break

        if stop_reason is not None:
            halt = getattr(plant, "halt", None)  # optional: command zero velocity to a real/low-level controller
            if halt is not None:
                halt()
        if fallback_count:
            events.append(
                f"norm operator singular (e = 0 or e in Ker(J^T)) at {fallback_count} iteration(s), "
                f"first at {fallback_first}: classical law/projector used there"
            )
        extras: dict[str, object] = dict(self.extras)
        report = getattr(plant, "report", None)  # optional: plant-specific metrics and events
        if report is not None:
            plant_extras, plant_events = report()
            extras.update(plant_extras)
            events.extend(plant_events)
        if stop_reason is not None:
            events.append(f"stopped: {stop_reason}")
        traj = Trajectory(
            columns=columns,
            data=rec.finish(),
            dt_s=self.dt_s,
            s_star=self.s_star,
            has_secondary=has_secondary,
            converged=converged,
            stop_reason=stop_reason,
            events=events,
            q_min=self.q_min,
            q_max=self.q_max,
            qdot_max=self.qdot_max,
            extras=extras,
        )
        if self.observer is not None:
            self.observer.on_finish(traj)
        return traj


def _log_twists(
    row: NDArray[np.float64],
    slots: tuple[int, int, int],
    twist_total: NDArray[np.float64],
    qdot_main: NDArray[np.float64],
    qdot_secondary: NDArray[np.float64],
    J_cam: NDArray[np.float64] | None,
    scale: float,
) -> None:
    """Total, main and secondary camera twists of the iteration; the parts carry the saturation factor."""
    c_twist, c_main, c_sec = slots
    row[c_twist : c_twist + 6] = twist_total
    if J_cam is None:
        row[c_main : c_main + 6] = scale * qdot_main
        row[c_sec : c_sec + 6] = scale * qdot_secondary
    else:
        row[c_main : c_main + 6] = scale * (J_cam @ qdot_main)
        row[c_sec : c_sec + 6] = scale * (J_cam @ qdot_secondary)


def _secondary_ratio(qdot_secondary: NDArray[np.float64], g: NDArray[np.float64] | None) -> float:
    """‖P g‖ / ‖g‖: how much of the secondary motion survives the projector (0 without g)."""
    if g is None:
        return 0.0
    g_norm = float(np.linalg.norm(g))
    return float(np.linalg.norm(qdot_secondary)) / g_norm if g_norm > 0.0 else 0.0
