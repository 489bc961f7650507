"""Convergence metrics of a run: what `vsredund check` compares and `metrics.json` holds.

Only quantities that are deterministic functions of the trajectory go here (no wall-clock times), so
that re-running a free-camera or kinematic scenario gives bit-identical metrics.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from vsredund.control.joint_limits import band_occupancy, joint_margin
from vsredund.trajectory import Trajectory

SECONDARY_ACTIVE_WEIGHT = 0.5  # an iteration counts as "secondary active" when P_||e|| weighs > 0.5 in P


def compute_metrics(traj: Trajectory) -> dict[str, Any]:
    error_norm = traj.column("error_norm")
    v = traj.twist()
    projector_weight = traj.column("projector_weight")
    ratio = traj.column("secondary_ratio")
    rows = len(traj)
    m: dict[str, Any] = {
        "converged": bool(traj.converged),
        "iterations": rows,
        # None (JSON null) when the run stopped before its first row: no NaN is ever written
        "final_error_norm": float(error_norm[-1]) if rows else None,
        "min_error_norm": float(error_norm.min()) if rows else None,
        "initial_error_norm": float(error_norm[0]) if rows else None,
        # Iterations in which the large operator dominates the projector (λ̄ > 0.5 for P_λ; every
        # iteration for P_||e||; none for P_e) and a secondary task exists to benefit from it.
        "secondary_active_iterations": int(np.count_nonzero(projector_weight > SECONDARY_ACTIVE_WEIGHT))
        if traj.has_secondary
        else 0,
        "secondary_share": float(ratio.mean()) if traj.has_secondary and rows else 0.0,
        "max_speed": float(np.linalg.norm(v[:, :3], axis=1).max()) if rows else 0.0,
        "max_angular_speed": float(np.linalg.norm(v[:, 3:], axis=1).max()) if rows else 0.0,
        "fallback_iterations": int(traj.column("fallback").sum()),
        "stop_reason": traj.stop_reason,
        "events": list(traj.events),
    }
    joints, rho = traj.joints, traj.band_rho
    if rho is not None:
        m["joint_limit_rho"] = rho  # the activation band the band metrics use
    if joints is not None and rows:
        q_min, q_max = joints.q_min_rad, joints.q_max_rad
        q = traj.block("q_", q_min.shape[0], start=1)
        # smallest distance of any joint to either of its position limits over the run [rad]
        m["min_joint_margin"] = joint_margin(q, q_min, q_max)
        if rho is not None:
            # iterations in which any joint is inside its activation band (the avoidance tasks' thresholds)
            band = band_occupancy(q, q_min, q_max, rho)
            m["band_iterations"] = int(np.count_nonzero(band.any(axis=1)))
    m.update(traj.extra_metrics)
    return m
