"""Convergence metrics of a run: what `vsredund check` compares and `metrics.json` holds.

Only quantities that are deterministic functions of the trajectory go here (no wall-clock times), so
that re-running a free-camera or kinematic scenario gives bit-identical metrics.

:class:`RowSummary` reduces the rows chunk by chunk, so that a run streamed to disk (whose rows are not kept
in memory) gets the same metrics as one kept whole: every metric is a first/last/min/max/count, exact over
any split into chunks, except two. ``secondary_share`` is a mean: its column is kept (8 bytes per iteration)
and averaged once at the end, exactly as over the whole column; ``realised_g_fraction`` is a ratio of two
sums, accumulated chunk by chunk (a split changes only the order of the additions).

**The secondary task's measures**, each defined here once. g is the secondary tasks' motion before the
projector (a camera twist for the free camera, joint velocities on an arm; ``g_k`` at iteration k) and P g
what the projector lets through (``ControlStep.qdot_secondary``); P is P_e, P_‖e‖ (orthogonal projectors)
or their convex blend (eq 2, 9, 24), symmetric with eigenvalues in [0, 1], so that (P g)·g = gᵀPg ∈ [0, ‖g‖²]
and ‖P g‖ ≤ ‖g‖. Every measure is 0 at an iteration without g or with g = 0, and every run measure is 0 for
a run without a secondary task.

``pg_norm_ratio`` (trajectory column)
    ‖P g_k‖ / ‖g_k‖: how much of g's size survives the projector at iteration k.
``pg_along_g`` (trajectory column)
    (P g_k)·g_k / ‖g_k‖²: the component of P g_k along g_k, as a fraction of g_k; 1 only when g_k lies in
    the range of P.
``g_norm`` (trajectory column)
    ‖g_k‖: the size of g (of a twist's six m/s and rad/s components, or of joint velocities in rad/s).
``secondary_active_iterations`` (metrics.json)
    The number of iterations whose ``projector_weight`` exceeds 0.5: the large operator P_‖e‖ weighs most
    in P (λ̄ > 0.5 for P_λ; every iteration for P_‖e‖, none for P_e).
``secondary_share`` (metrics.json)
    The mean over every iteration of ``pg_norm_ratio``: the share of the secondary motion the projector let
    through, per iteration, averaged; iterations without g count as 0, and g's size does not count.
``realised_g_fraction`` (metrics.json)
    Σ_k (P g_k)·g_k / Σ_k ‖g_k‖² (= Σ ``pg_along_g``·``g_norm``² / Σ ``g_norm``²): the fraction of the run's
    g that was realised along g, each iteration weighted by ‖g_k‖², so not diluted by iterations without g,
    and iterations where g is tiny (a ratio of round-off) weigh nothing.

``secondary_share`` is the headline number (its name since issue 2; what ``vsredund run``, ``compare`` and the
sweep report show); ``realised_g_fraction`` is its complement that sees g's size (halving g where P
passes it and doubling it where P blocks it moves it, not ``secondary_share``). The names of vsredund
0.1.0: :data:`RENAMED_METRICS` and :func:`vsredund.trajectory.current_column`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsredund.control.joint_limits import band_occupancy, joint_margin
from vsredund.plant import JointInfo
from vsredund.trajectory import Q_PREFIX, Trajectory

__all__ = ["RENAMED_METRICS", "SECONDARY_ACTIVE_WEIGHT", "RowSummary", "compute_metrics", "current_metric"]

SECONDARY_ACTIVE_WEIGHT = 0.5  # an iteration counts as "secondary active" when P_||e|| weighs > 0.5 in P

# metrics renamed since vsredund 0.1.0 (old name → today's), read under today's name for one release
RENAMED_METRICS = {"realised_secondary_fraction": "realised_g_fraction"}


def current_metric(name: str) -> str | None:
    """Today's name of a metric vsredund 0.1.0 wrote under another name, or None when `name` was not renamed
    (for reading old metrics.json and golden files, until the next release)."""
    return RENAMED_METRICS.get(name)


class RowSummary:
    """The metrics' reductions of trajectory rows, fed one chunk (rows × columns) at a time."""

    def __init__(self, columns: list[str], joints: JointInfo | None, band_rho: float | None) -> None:
        index = {name: i for i, name in enumerate(columns)}
        self._c_error, self._c_weight = index["error_norm"], index["projector_weight"]
        self._c_norm_ratio, self._c_fallback, self._c_v = index["pg_norm_ratio"], index["fallback"], index["vx"]
        self._c_along_g, self._c_g_norm = index["pg_along_g"], index["g_norm"]
        self._c_q = index.get(f"{Q_PREFIX}_1")
        self._joints, self._band_rho = joints, band_rho
        self.rows = 0
        self.first_error = self.last_error = self.min_error = 0.0
        self.active = self.fallback = self.band = 0
        self.max_v = self.max_w = 0.0
        self.min_margin = np.inf
        self._norm_ratios: list[NDArray[np.float64]] = []
        # Σ (P g)·g and Σ ‖g‖² over the rows: realised_g_fraction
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
        self._norm_ratios.append(rows[:, self._c_norm_ratio].copy())
        g2 = rows[:, self._c_g_norm] ** 2
        self._realised_g2 += float(np.dot(rows[:, self._c_along_g], g2))  # pg_along_g·‖g‖² = (P g)·g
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

    def secondary_share(self) -> float:
        """The mean of ``pg_norm_ratio`` over the rows (the module's table)."""
        return float(np.concatenate(self._norm_ratios).mean()) if self.rows else 0.0

    def realised_g_fraction(self) -> float:
        """Σ_k (P g_k)·g_k / Σ_k ‖g_k‖² over the rows (the module's table; 0 when g is zero all along)."""
        return self._realised_g2 / self._total_g2 if self._total_g2 > 0.0 else 0.0


def compute_metrics(traj: Trajectory) -> dict[str, Any]:
    summary = traj.summary
    if not isinstance(summary, RowSummary):  # the rows are in memory (no summary): one chunk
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
        # the secondary task's measures: the module's table
        "secondary_active_iterations": summary.active if traj.has_secondary else 0,
        "secondary_share": summary.secondary_share() if traj.has_secondary and rows else 0.0,
        "realised_g_fraction": summary.realised_g_fraction() if traj.has_secondary else 0.0,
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
