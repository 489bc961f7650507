"""Convergence metrics of a run: what `vsredund check` compares and `metrics.json` holds.

Only quantities that are deterministic functions of the trajectory go here (no wall-clock times), so
that re-running a free-camera or kinematic scenario gives bit-identical metrics.

:class:`RowSummary` reduces the rows chunk by chunk, so that a run streamed to disk (whose rows are not kept
in memory) gets the same metrics as one kept whole: every metric is a first/last/min/max/count, exact over
any split into chunks, except the two means of the secondary task, for which the columns they need are kept
(8 bytes per iteration each) and averaged once at the end, exactly as over the whole columns.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsredund.control.joint_limits import band_occupancy, joint_margin
from vsredund.plant import JointInfo
from vsredund.trajectory import Q_PREFIX, Trajectory

__all__ = ["SECONDARY_ACTIVE_WEIGHT", "RowSummary", "compute_metrics"]

SECONDARY_ACTIVE_WEIGHT = 0.5  # an iteration counts as "secondary active" when P_||e|| weighs > 0.5 in P


class RowSummary:
    """The metrics' reductions of trajectory rows, fed one chunk (rows × columns) at a time."""

    def __init__(self, columns: list[str], joints: JointInfo | None, band_rho: float | None) -> None:
        index = {name: i for i, name in enumerate(columns)}
        self._c_error, self._c_weight = index["error_norm"], index["projector_weight"]
        self._c_ratio, self._c_fallback, self._c_v = index["secondary_ratio"], index["fallback"], index["vx"]
        self._c_fraction, self._c_g_norm = index["secondary_fraction"], index["g_norm"]
        self._c_q = index.get(f"{Q_PREFIX}_1")
        self._joints, self._band_rho = joints, band_rho
        self.rows = 0
        self.first_error = self.last_error = self.min_error = 0.0
        self.active = self.fallback = self.band = 0
        self.max_v = self.max_w = 0.0
        self.min_margin = np.inf
        self._ratios: list[NDArray[np.float64]] = []
        # Σ (P g)·g and Σ ‖g‖² over the rows: the realised fraction of g over the run, weighted by ‖g‖²
        self._realised_g2 = self._total_g2 = 0.0

    def update(self, rows: NDArray[np.float64]) -> None:
        if not rows.shape[0]:
            return
        error_norm = rows[:, self._c_error]
        if not self.rows:
            self.first_error, self.min_error = float(error_norm[0]), float(error_norm[0])
        self.rows += rows.shape[0]
        self.last_error = float(error_norm[-1])
        self.min_error = min(self.min_error, float(error_norm.min()))
        self.active += int(np.count_nonzero(rows[:, self._c_weight] > SECONDARY_ACTIVE_WEIGHT))
        self._ratios.append(rows[:, self._c_ratio].copy())
        g2 = rows[:, self._c_g_norm] ** 2
        self._realised_g2 += float(np.dot(rows[:, self._c_fraction], g2))  # fraction·‖g‖² = (P g)·g
        self._total_g2 += float(g2.sum())
        v = rows[:, self._c_v : self._c_v + 6]
        self.max_v = max(self.max_v, float(np.linalg.norm(v[:, :3], axis=1).max()))
        self.max_w = max(self.max_w, float(np.linalg.norm(v[:, 3:], axis=1).max()))
        self.fallback += int(rows[:, self._c_fallback].sum())
        joints = self._joints
        if joints is not None and self._c_q is not None:
            q = rows[:, self._c_q : self._c_q + joints.q_min_rad.shape[0]]
            # smallest distance of any joint to either of its position limits over the run [rad]
            self.min_margin = min(self.min_margin, joint_margin(q, joints.q_min_rad, joints.q_max_rad))
            if self._band_rho is not None:
                # iterations in which any joint is inside its activation band (the avoidance tasks' thresholds)
                band = band_occupancy(q, joints.q_min_rad, joints.q_max_rad, self._band_rho)
                self.band += int(np.count_nonzero(band.any(axis=1)))

    def mean_ratio(self) -> float:
        return float(np.concatenate(self._ratios).mean()) if self.rows else 0.0

    def mean_fraction(self) -> float:
        """Σ_k (P g_k)·g_k / Σ_k ‖g_k‖²: the share of the run's secondary motion g that P let through, each
        iteration weighted by ‖g_k‖² (0 when g is zero all along). Weighting by ‖g‖² keeps iterations where g
        is tiny (a task barely active, a gain scaled down to round-off) from counting like the others: their
        ratio of two near-zero numbers is noise."""
        return self._realised_g2 / self._total_g2 if self._total_g2 > 0.0 else 0.0


def compute_metrics(traj: Trajectory) -> dict[str, Any]:
    summary = traj.summary
    if summary is None:  # the rows are in memory: one chunk
        summary = RowSummary(traj.columns, traj.joints, traj.band_rho)
        summary.update(traj.data)
    rows = summary.rows
    m: dict[str, Any] = {
        "converged": bool(traj.converged),
        "iterations": rows,
        # None (JSON null) when the run stopped before its first row: no NaN is ever written
        "final_error_norm": summary.last_error if rows else None,
        "min_error_norm": summary.min_error if rows else None,
        "initial_error_norm": summary.first_error if rows else None,
        # Iterations in which the large operator dominates the projector (λ̄ > 0.5 for P_λ; every
        # iteration for P_||e||; none for P_e) and a secondary task exists to benefit from it.
        "secondary_active_iterations": summary.active if traj.has_secondary else 0,
        "secondary_share": summary.mean_ratio() if traj.has_secondary and rows else 0.0,
        # The realised fraction of g over the run, Σ (P g)·g / Σ ‖g‖²: unlike secondary_share it is not diluted
        # by iterations without a secondary motion (a joint-limit task outside its band), and it weighs each
        # iteration by how much g there was.
        "realised_secondary_fraction": summary.mean_fraction() if traj.has_secondary else 0.0,
        "max_speed": summary.max_v,
        "max_angular_speed": summary.max_w,
        "fallback_iterations": summary.fallback,
        "stop_reason": traj.stop_reason,
        "events": list(traj.events),
    }
    rho = traj.band_rho
    if rho is not None:
        m["joint_limit_rho"] = rho  # the activation band the band metrics use
    if traj.joints is not None and rows:
        m["min_joint_margin"] = summary.min_margin
        if rho is not None:
            m["band_iterations"] = summary.band
    m.update(traj.extra_metrics)
    return m
