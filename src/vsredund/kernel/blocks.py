"""The building blocks of the compiled iteration (numba, scalar loops, no allocation): the switching weight and
gain schedule (eq 25, 26, 30), the pseudo-inverse's SVD by one-sided Jacobi, the interaction matrix of points
and the SE(3) exponential. :mod:`vsredund.kernel.loop` assembles them into the control law and the loop;
each mirrors its numpy reference (named in its docstring) and a test holds the two to 1e-12.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from vsredund.control.switching import SIGMOID_AT_E0, SIGMOID_AT_E1, adaptive_gain_factor
from vsredund.control.switching import sigmoid as _sigmoid
from vsredund.kernel.codes import GAIN_CONSTANT, GAIN_ERROR_NORM, SWITCH_VISP
from vsredund.kernel.jit import njit

__all__ = [
    "beta",
    "exp_se3_into",
    "interaction_rows",
    "scheduled_gain",
    "sigmoid",
    "svd_jacobi",
    "switch_weight",
]

# The reference's own constants and sigmoid, imported: numba reads module globals as compile-time constants,
# and jit.SOURCES_HASH recompiles the kernel when a module defining them changes.
sigmoid = njit(_sigmoid)  # eq 26, compiled from control/switching.py: one copy of the formula
beta = njit(adaptive_gain_factor)  # eq 30, likewise
_JACOBI_TOL = 1e-15  # columns count as orthogonal once |aᵀb| ≤ tol·‖a‖‖b‖ (one-sided Jacobi)
_JACOBI_SWEEPS = 60  # far more than the 6–10 sweeps an 8×7 matrix needs


@njit
def switch_weight(error_norm: float, e0: float, e1: float, switch: int) -> float:
    """λ̄(‖e‖) of eq 25 as control/switching.switch_weight: 0 below e0, 1 above e1, the sigmoid of eq 26
    between, rescaled to exactly 0 at e0 and 1 at e1 (paper) or as is (ViSP 3.5)."""
    if error_norm > e1:
        return 1.0
    if error_norm < e0:
        return 0.0
    if switch == SWITCH_VISP:
        return sigmoid(error_norm, e0, e1)
    return (sigmoid(error_norm, e0, e1) - SIGMOID_AT_E0) / (SIGMOID_AT_E1 - SIGMOID_AT_E0)


@njit
def scheduled_gain(schedule: int, gain0: float, error_norm: float, weight: float) -> float:
    """λ of the iteration: constant, λ0‖e‖ (Fig. 2d), or λ0 β with β = 1 − λ̄ + ‖e‖λ̄ (eq 30)."""
    if schedule == GAIN_CONSTANT:
        return gain0
    if schedule == GAIN_ERROR_NORM:
        return gain0 * error_norm
    return gain0 * beta(error_norm, weight)


@njit
def svd_jacobi(J: NDArray[np.float64], A: NDArray[np.float64], V: NDArray[np.float64]) -> None:
    """One-sided (Hestenes) Jacobi SVD: on return A = U Σ (orthogonal columns, ‖A_j‖ = σ_j) and J = A Vᵀ.

    numba's np.linalg needs SciPy's LAPACK; plane rotations on the columns are as accurate as LAPACK's SVD
    (no JᵀJ is formed, so small singular values keep their relative accuracy) and allocate nothing.
    """
    k, n = J.shape
    A[:, :] = J
    V[:, :] = 0.0
    for j in range(n):
        V[j, j] = 1.0
    for _ in range(_JACOBI_SWEEPS):
        rotated = False
        for p in range(n - 1):
            for q in range(p + 1, n):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for i in range(k):
                    alpha += A[i, p] * A[i, p]
                    beta += A[i, q] * A[i, q]
                    gamma += A[i, p] * A[i, q]
                if gamma == 0.0 or abs(gamma) <= _JACOBI_TOL * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = c * t
                for i in range(k):
                    ap = A[i, p]
                    aq = A[i, q]
                    A[i, p] = c * ap - s * aq
                    A[i, q] = s * ap + c * aq
                for i in range(n):
                    vp = V[i, p]
                    vq = V[i, q]
                    V[i, p] = c * vp - s * vq
                    V[i, q] = s * vp + c * vq
        if not rotated:
            return


@njit
def interaction_rows(s: NDArray[np.float64], Z: NDArray[np.float64], L: NDArray[np.float64], w: float) -> None:
    """L += w · L_s(s, Z) (Chaumette & Hutchinson 2006, eq 11), as vision/features.interaction_matrix."""
    for p in range(Z.shape[0]):
        x = s[2 * p]
        y = s[2 * p + 1]
        inv_Z = 1.0 / Z[p]
        L[2 * p, 0] += w * -inv_Z
        L[2 * p, 2] += w * (x * inv_Z)
        L[2 * p, 3] += w * (x * y)
        L[2 * p, 4] += w * -(1.0 + x * x)
        L[2 * p, 5] += w * y
        L[2 * p + 1, 1] += w * -inv_Z
        L[2 * p + 1, 2] += w * (y * inv_Z)
        L[2 * p + 1, 3] += w * (1.0 + y * y)
        L[2 * p + 1, 4] += w * -(x * y)
        L[2 * p + 1, 5] += w * -x


@njit
def exp_se3_into(twist: NDArray[np.float64], dt_s: float, out: NDArray[np.float64]) -> None:
    """exp([twist]·dt) into out (4×4): ViSP's vpExponentialMap::direct, as spatial.exp_se3."""
    vx = twist[0] * dt_s
    vy = twist[1] * dt_s
    vz = twist[2] * dt_s
    ux = twist[3] * dt_s
    uy = twist[4] * dt_s
    uz = twist[5] * dt_s
    t2 = ux * ux + uy * uy + uz * uz
    theta = math.sqrt(t2)
    if theta < 1e-3:  # Taylor series, as spatial.exp_se3 (the closed forms cancel for small θ)
        sinc = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
        mcosc = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        msinc = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
    else:
        sinc = math.sin(theta) / theta
        mcosc = (1.0 - math.cos(theta)) / t2
        msinc = (1.0 - sinc) / t2
    # Rodrigues (spatial._rotation_rows): R = I + a[u]× + b(uuᵀ − θ²I)
    if theta < 1e-8:
        a = 1.0
        b = 0.5
    else:
        a = math.sin(theta) / theta
        b = (1.0 - math.cos(theta)) / t2
    out[0, 0] = 1.0 + b * (ux * ux - t2)
    out[0, 1] = b * ux * uy - a * uz
    out[0, 2] = b * ux * uz + a * uy
    out[1, 0] = b * ux * uy + a * uz
    out[1, 1] = 1.0 + b * (uy * uy - t2)
    out[1, 2] = b * uy * uz - a * ux
    out[2, 0] = b * ux * uz - a * uy
    out[2, 1] = b * uy * uz + a * ux
    out[2, 2] = 1.0 + b * (uz * uz - t2)
    u_dot_v = ux * vx + uy * vy + uz * vz
    out[0, 3] = sinc * vx + mcosc * (uy * vz - uz * vy) + msinc * ux * u_dot_v
    out[1, 3] = sinc * vy + mcosc * (uz * vx - ux * vz) + msinc * uy * u_dot_v
    out[2, 3] = sinc * vz + mcosc * (ux * vy - uy * vx) + msinc * uz * u_dot_v
    out[3, 0] = 0.0
    out[3, 1] = 0.0
    out[3, 2] = 0.0
    out[3, 3] = 1.0
