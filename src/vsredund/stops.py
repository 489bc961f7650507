"""How a run's stops and events are worded: functions of plain values, so that the numpy loop
(:mod:`vsredund.servo`) and the compiled engine (:mod:`vsredund.kernel`) word them alike."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "RunawayBounds",
    "at_iteration",
    "diverged_reason",
    "fallback_event",
    "non_finite_reason",
    "runaway_reason",
    "stopped_event",
]

_DEGENERATE_DEPTH_M = 0.01  # a point closer than 1 cm to the camera plane: no bundled scenario comes near


def at_iteration(reason: str, k: int) -> str:
    """A stop the plant raised (ServoStop), at iteration k."""
    return f"{reason} at iteration {k}"


def non_finite_reason(k: int) -> str:
    return f"non-finite command at iteration {k}"


def diverged_reason(k: int, error_norm: float) -> str:
    return f"diverged at iteration {k} (‖e‖ = {error_norm:.3g})"


def fallback_event(count: int, first: int) -> str:
    """The event of a run whose norm law / operator was singular at `count` iterations, the first at `first`."""
    return (
        f"norm operator singular (e = 0 or e in Ker(J^T)) at {count} iteration(s), "
        f"first at {first}: classical law/projector used there"
    )


def stopped_event(reason: str) -> str:
    return f"stopped: {reason}"


class RunawayBounds(NamedTuple):
    """The runaway guard: a command beyond these is physically absurd (inf: no bound)."""

    linear_speed_mps: float
    angular_speed_rad_s: float
    joint_speed_rad_s: float  # arms: any |q̇_i|


def runaway_reason(
    k: int,
    twist: NDArray[np.float64],
    qdot: NDArray[np.float64],
    gain: float,
    Z: NDArray[np.float64],
    J: NDArray[np.float64],
    bounds: RunawayBounds,
    goal_depths_m: NDArray[np.float64] | None,
    dt_s: float,
) -> str:
    """Which bound the command of iteration k broke (camera twist (m/s, rad/s), q̇ [rad/s]), by how much, and
    the likely cause from the gain λ [1/s], the depths Z [m], the task Jacobian J, the goal depths Z* [m] and
    the period dt [s]. Computed only on the stop, so the guard itself costs two dot products per iteration."""
    # hypot does not overflow where the squares do: a speed of 1e200 m/s is named as such, not as inf
    vx, vy, vz, wx, wy, wz = twist.tolist()
    v_mps, w_rad_s = math.hypot(vx, vy, vz), math.hypot(wx, wy, wz)
    if v_mps > bounds.linear_speed_mps:
        what = f"‖v‖ = {v_mps:.3g} m/s > {bounds.linear_speed_mps:g} m/s"
    elif w_rad_s > bounds.angular_speed_rad_s:
        what = f"‖ω‖ = {np.degrees(w_rad_s):.3g} deg/s > {np.degrees(bounds.angular_speed_rad_s):.4g} deg/s"
    else:
        i = int(np.argmax(np.abs(qdot)))
        what = f"|q̇_{i + 1}| = {abs(qdot[i]):.3g} rad/s > {bounds.joint_speed_rad_s:g} rad/s"
    cause = _likely_cause(gain, Z, J, goal_depths_m, dt_s)
    return f"runaway command at iteration {k}: {what} (likely cause: {cause})"


def _likely_cause(
    gain: float, Z: NDArray[np.float64], J: NDArray[np.float64], goal_depths_m: NDArray[np.float64] | None, dt_s: float
) -> str:
    # L_s has 1/Z terms and s = X/Z: a depth near (or behind) the camera plane, now or at the goal, makes
    # the features and the command explode
    z_min_m = float(np.min(Z))
    if z_min_m < _DEGENERATE_DEPTH_M:
        return f"a degenerate depth: Z = {z_min_m:.3g} m, the target on or behind the camera plane"
    if goal_depths_m is not None and float(np.min(goal_depths_m)) < _DEGENERATE_DEPTH_M:
        return f"a degenerate goal depth: Z* = {float(np.min(goal_depths_m)):.3g} m, the goal pose almost on the camera"
    gain_dt = gain * dt_s
    if gain_dt >= 1.0:  # the discrete loop e_k+1 ≈ (1 − λ·dt) e_k overshoots once λ·dt ≥ 1
        return (
            f"gain too high: lambda = {gain:.3g} 1/s with dt = {dt_s:g} s gives lambda·dt = "
            f"{gain_dt:.3g} >= 1 (lower [controller] gain or dt)"
        )
    sigma = np.linalg.svd(J, compute_uv=False)
    sigma_min = float(sigma[min(J.shape) - 1])
    return (
        f"a near-singular task Jacobian (smallest singular value {sigma_min:.3g}, largest {float(sigma[0]):.3g}): "
        "typically the target seen from behind or edge-on, or an interaction-matrix depth choice "
        "([controller] depth) that is singular at this pose; check [camera] start / goal, the target pose and dt"
    )
