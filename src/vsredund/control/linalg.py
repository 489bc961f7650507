"""Small linear-algebra helpers shared by the control laws: input checks and a pseudo-inverse with a
documented cut-off. Pure numpy."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

_lapack_thin_svd: np.ufunc | None
try:  # the LAPACK gufunc behind np.linalg.svd(a, full_matrices=False): see thin_svd
    from numpy.linalg import _umath_linalg

    _lapack_thin_svd = _umath_linalg.svd_s
except (ImportError, AttributeError):  # a numpy that moved it: thin_svd is np.linalg.svd itself
    _lapack_thin_svd = None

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


def thin_svd(J: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(U, σ, Vᵀ) = ``np.linalg.svd(J, full_matrices=False)`` for a real k×n matrix, bit for bit.

    It calls the LAPACK gufunc np.linalg.svd calls, without np.linalg.svd's Python layer (array wrapping, dtype
    dispatch and an ``np.errstate`` context): on the loop's 8×6 matrix that layer takes 4 µs of the call's 12
    alone (timeit), and the free-camera iteration goes from ~44 µs to ~36 µs without it (paper-case2b, CPU
    time, best of 150 runs: more than the 4 µs measured alone). The gufunc is private to numpy:
    where it is missing this is np.linalg.svd. What the errstate context did is done here: when LAPACK fails
    to converge (a NaN in J) the gufunc fills every output with NaN, with numpy's "invalid value" warning, and
    this raises np.linalg.svd's LinAlgError; a J that LAPACK decomposes into NaNs without failing (an inf in
    it) gives those NaNs, as np.linalg.svd does.
    """
    if _lapack_thin_svd is None:
        U, sigma, Vt = np.linalg.svd(J, full_matrices=False)
        return U, sigma, Vt
    U, sigma, Vt = _lapack_thin_svd(J)
    if sigma.shape[0] and math.isnan(sigma[0]) and math.isnan(Vt[0, 0]):  # the failure's all-NaN outputs
        raise np.linalg.LinAlgError("SVD did not converge")
    return U, sigma, Vt


def pinv_factors(
    J: NDArray[np.float64], rcond: float = PINV_RCOND
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """J⁺ = V_r Σ_r⁻¹ U_rᵀ as (U_r, 1/σ_r, V_rᵀ): the thin SVD restricted to the r singular values above
    rcond·σ_max (the rest are cut to zero, as ViSP's vpMatrix::pseudoInverse does).

    The loop needs J⁺e and J⁺J·g, never J⁺ itself: with the factors both are three matrix–vector
    products, and P_e = I − J⁺J = I − V_r V_rᵀ (eq 2) is applied without forming it.
    """
    U, sigma, Vt = thin_svd(J)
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
