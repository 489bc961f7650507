"""The joint-limit bands shared by both avoidance tasks and the metrics: validated limits, activation
thresholds, band occupancy and the joint margin (see the package docstring for the thresholds)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vsredund.control.linalg import as_vector

# ViSP's transition sigmoid is 1 / (1 + exp(−12·x + 6)) over the critical band, x ∈ [0, 1]: steepness 12,
# centred at x = 1/2. It equals 0.0025 at x = 0 and 0.9975 at x = 1, so ViSP's correction jumps by
# 0.25 % at both edges; we rescale it to be exactly 0 and 1 there (see transition), keeping its shape.
_SIGMOID_STEEPNESS = 12.0


# --------------------------------------------------------------------------------------------------------
# validation and thresholds (shared)
# --------------------------------------------------------------------------------------------------------


def _limits(q_min_rad: object, q_max_rad: object) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Validated (q_min, q_max) as read-only float vectors of one size, with q_min < q_max componentwise."""
    q_min = as_vector(q_min_rad, "q_min_rad")
    q_max = as_vector(q_max_rad, "q_max_rad", q_min.shape[0])
    if q_min.shape[0] == 0:
        raise ValueError("q_min_rad and q_max_rad must have at least one joint")
    bad = np.flatnonzero(~(q_min < q_max))
    if bad.size:
        raise ValueError(
            f"q_min_rad < q_max_rad is required for every joint; it fails for joints {bad.tolist()} "
            f"(q_min={q_min[bad].tolist()}, q_max={q_max[bad].tolist()})"
        )
    q_min = q_min.copy()
    q_max = q_max.copy()
    q_min.setflags(write=False)
    q_max.setflags(write=False)
    return q_min, q_max


def _check_open(value: float, name: str, low: float, high: float) -> float:
    """`value` as a float in the open interval (low, high), or a ValueError naming it and the range."""
    v = float(value)
    if not (low < v < high):  # also rejects NaN
        raise ValueError(f"{name} must satisfy {low:g} < {name} < {high:g}, got {value!r}")
    return v


def activation_thresholds(
    q_min_rad: NDArray[np.float64], q_max_rad: NDArray[np.float64], rho: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(q_l0_min, q_l0_max) = (q_min + ρΔq, q_max − ρΔq) in rad: where avoidance starts acting.

    Chaumette & Marchand 2001, Sec. II (the thresholds q̄_min, q̄_max of the gradient cost) and ViSP's
    q_l0; a fraction of each joint's own range so that joints with very different ranges are treated alike.
    """
    span = q_max_rad - q_min_rad
    return q_min_rad + rho * span, q_max_rad - rho * span


def _configurations(q_rad: object, n: int) -> NDArray[np.float64]:
    """q as an n-vector or a T×n run of configurations (rows), finite, or a ValueError naming q_rad."""
    q = np.asarray(q_rad, dtype=np.float64)
    if q.ndim not in (1, 2) or q.shape[-1] != n or not np.all(np.isfinite(q)):
        raise ValueError(f"q_rad must be a finite {n}-vector or a T×{n} array, got shape {q.shape}")
    return q


def band_occupancy(q_rad: object, q_min_rad: object, q_max_rad: object, rho: float) -> NDArray[np.bool_]:
    """Which joints are inside their activation band: q_i < q_min_i + ρΔq_i or q_i > q_max_i − ρΔq_i.

    For metrics (how often, and which joints, the avoidance is engaged); same thresholds as both tasks
    (Chaumette & Marchand 2001, Sec. II; ViSP's q_l0). A joint beyond its limit counts as in the band.
    ``q_rad`` is one configuration (n) or a run (T×n); the result has its shape.
    """
    q_min, q_max = _limits(q_min_rad, q_max_rad)
    rho_ = _check_open(rho, "rho", 0.0, 0.5)
    q = _configurations(q_rad, q_min.shape[0])
    low, high = activation_thresholds(q_min, q_max, rho_)
    return (q < low) | (q > high)


def joint_margin(q_rad: object, q_min_rad: object, q_max_rad: object) -> float:
    """Smallest distance (rad) from any joint to its nearer limit: min_i min(q_i − q_min_i, q_max_i − q_i).

    A scalar safety metric (negative when a joint is beyond a limit), the quantity the joint-limit
    experiments of Marey & Chaumette watch; unit-consistent only when all joints are revolute (rad).
    ``q_rad`` is one configuration (n) or a run (T×n): the smallest margin over all of it.
    """
    q_min, q_max = _limits(q_min_rad, q_max_rad)
    q = _configurations(q_rad, q_min.shape[0])
    return float(np.min(np.minimum(q - q_min, q_max - q)))
