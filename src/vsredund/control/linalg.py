"""Small linear-algebra helpers shared by the control laws: input checks and a pseudo-inverse with a
documented cut-off. Pure numpy."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

# Singular values below PINV_RCOND × σ_max are treated as zero. 1e-6 is ViSP's vpServo default
# (vpServo::setPseudoInverseThreshold), so rank-deficient Jacobians are inverted as ViSP would.
PINV_RCOND = 1e-6


def as_vector(value: object, name: str, size: int | None = None) -> NDArray[np.float64]:
    """`value` as a finite 1-D float array, or a ValueError naming the argument."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be a 1-D vector, got an array of shape {arr.shape}")
    if size is not None and arr.shape[0] != size:
        raise ValueError(f"{name} must have {size} components, got {arr.shape[0]}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    return arr


def as_matrix(value: object, name: str, rows: int | None = None, cols: int | None = None) -> NDArray[np.float64]:
    """`value` as a finite 2-D float array, or a ValueError naming the argument."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D matrix, got an array of shape {arr.shape}")
    if rows is not None and arr.shape[0] != rows:
        raise ValueError(f"{name} must have {rows} rows, got shape {arr.shape}")
    if cols is not None and arr.shape[1] != cols:
        raise ValueError(f"{name} must have {cols} columns, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def pinv_factors(
    J: NDArray[np.float64], rcond: float = PINV_RCOND
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """J⁺ = V_r Σ_r⁻¹ U_rᵀ as (U_r, 1/σ_r, V_rᵀ): the thin SVD restricted to the r singular values above
    rcond·σ_max (the rest are cut to zero, as ViSP's vpMatrix::pseudoInverse does).

    The loop needs J⁺e and J⁺J·g, never J⁺ itself: with the factors both are three matrix–vector
    products, and P_e = I − J⁺J = I − V_r V_rᵀ (eq 2) is applied without forming it.
    """
    U, sigma, Vt = np.linalg.svd(J, full_matrices=False)
    values = sigma.tolist()
    cut = rcond * values[0] if values else 0.0
    if values and values[-1] > cut:  # full rank, the loop's usual case: nothing to cut
        return U, 1.0 / sigma, Vt
    rank = sum(1 for v in values if v > cut)  # σ is sorted decreasingly: the kept ones are a prefix
    return U[:, :rank], 1.0 / sigma[:rank], Vt[:rank]


def pinv(J: NDArray[np.float64], rcond: float = PINV_RCOND) -> NDArray[np.float64]:
    """Moore–Penrose pseudo-inverse J⁺ by SVD, singular values below rcond·σ_max cut to zero.

    Same result as ``np.linalg.pinv(J, rcond)`` (tested), at half its cost on the servo loop's 8×6 and 8×7
    matrices: one thin SVD and one scaled product, without pinv's generic broadcasting machinery.
    """
    U_r, inv_sigma, Vt_r = pinv_factors(J, rcond)
    return np.asarray((Vt_r.T * inv_sigma) @ U_r.T, dtype=np.float64)
