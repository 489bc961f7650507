"""Rigid-body helpers in pure numpy: homogeneous transforms, θu rotation vectors, the SE(3) exponential.

Naming: ``T_a_b`` is the 4×4 pose of frame b expressed in frame a (maps b-coordinates to a-coordinates),
so ``T_a_c = T_a_b @ T_b_c``. Twists are (v, ω) with v in m/s and ω in rad/s.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

_SMALL_ANGLE = 1e-8


def skew(w: NDArray[np.float64]) -> NDArray[np.float64]:
    """[w]×, so that skew(w) @ x == cross(w, x)."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def _rotation_rows(ux: float, uy: float, uz: float) -> tuple[tuple[float, float, float], ...]:
    """Rodrigues' formula R = I + (sin θ/θ)[u]× + ((1 − cos θ)/θ²)[u]×² on scalars (θ = ‖u‖, rad).

    Written out with [u]×² = uuᵀ − θ²I, so that one rotation costs a few float operations instead of
    several small numpy arrays; below θ = 1e-8 the coefficients are their limits 1 and 1/2.
    """
    t2 = ux * ux + uy * uy + uz * uz
    theta = math.sqrt(t2)
    if theta < _SMALL_ANGLE:
        a, b = 1.0, 0.5
    else:
        a, b = math.sin(theta) / theta, (1.0 - math.cos(theta)) / t2
    return (
        (1.0 + b * (ux * ux - t2), b * ux * uy - a * uz, b * ux * uz + a * uy),
        (b * ux * uy + a * uz, 1.0 + b * (uy * uy - t2), b * uy * uz - a * ux),
        (b * ux * uz - a * uy, b * uy * uz + a * ux, 1.0 + b * (uz * uz - t2)),
    )


def rotation_from_thetau(thetau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rodrigues' formula: the rotation of angle ‖θu‖ (rad) about θu/‖θu‖."""
    ux, uy, uz = np.asarray(thetau, dtype=np.float64).tolist()
    return np.array(_rotation_rows(ux, uy, uz))


def thetau_from_rotation(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverse of :func:`rotation_from_thetau` (θ in [0, π]), robust near 0 and near π."""
    cos_theta = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    theta = float(np.arccos(cos_theta))
    axis_sin = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    if theta < 1e-6:
        return axis_sin  # sin θ ≈ θ: the antisymmetric part is θu itself
    if theta < np.pi - 1e-6:
        return axis_sin * (theta / np.sin(theta))
    # Near π the antisymmetric part vanishes: read the axis from the symmetric part R = 2uuᵀ - I.
    B = (R + np.eye(3)) / 2.0
    i = int(np.argmax(np.diag(B)))
    u = B[:, i] / np.sqrt(B[i, i])
    if np.dot(u, axis_sin) < 0:
        u = -u
    return u * theta


def pose_matrix(R: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def pose_from_vector(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """The paper's pose (tx, ty, tz [m], θux, θuy, θuz [deg]) as a 4×4 transform."""
    p = np.asarray(p, dtype=np.float64)
    return pose_matrix(rotation_from_thetau(np.deg2rad(p[3:6])), p[:3])


def vector_from_pose(T: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverse of :func:`pose_from_vector`: (t [m], θu [deg])."""
    return np.concatenate([T[:3, 3], np.rad2deg(thetau_from_rotation(T[:3, :3]))])


def inverse(T: NDArray[np.float64]) -> NDArray[np.float64]:
    R = T[:3, :3]
    return pose_matrix(R.T, -R.T @ T[:3, 3])


def exp_se3(twist: NDArray[np.float64], dt_s: float) -> NDArray[np.float64]:
    """exp([twist]·dt): the displacement of a frame moving at a constant body twist for dt seconds.

    Same closed form as ViSP's vpExponentialMap::direct: θu = ω·dt and t = V(θu)·v·dt with
    V = sinc θ·I + (1 − cos θ)/θ²·[u]× + (θ − sin θ)/θ³·uuᵀ (u = θu here, not normalised), evaluated on
    scalars: the loop calls it every iteration and six floats do not need numpy.
    """
    vx, vy, vz, wx, wy, wz = np.asarray(twist, dtype=np.float64)[:6].tolist()
    vx, vy, vz, ux, uy, uz = vx * dt_s, vy * dt_s, vz * dt_s, wx * dt_s, wy * dt_s, wz * dt_s  # v·dt, θu = ω·dt
    t2 = ux * ux + uy * uy + uz * uz
    theta = math.sqrt(t2)
    if theta < 1e-3:
        # Taylor series: the closed forms below lose digits to cancellation for small θ (1 − sinc θ ≈ θ²/6);
        # the series are exact to float64 here (next terms are O(θ⁶) ≤ 1e-18).
        sinc = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
        mcosc = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
        msinc = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0
    else:
        sinc = math.sin(theta) / theta
        mcosc = (1.0 - math.cos(theta)) / t2
        msinc = (1.0 - sinc) / t2
    # t = V v_dt, V = sinc·I + mcosc·[u]× + msinc·uuᵀ
    u_dot_v = ux * vx + uy * vy + uz * vz
    tx = sinc * vx + mcosc * (uy * vz - uz * vy) + msinc * ux * u_dot_v
    ty = sinc * vy + mcosc * (uz * vx - ux * vz) + msinc * uy * u_dot_v
    tz = sinc * vz + mcosc * (ux * vy - uy * vx) + msinc * uz * u_dot_v
    r0, r1, r2 = _rotation_rows(ux, uy, uz)
    # one flat tuple: numpy converts it faster than nested rows
    return np.array((*r0, tx, *r1, ty, *r2, tz, 0.0, 0.0, 0.0, 1.0)).reshape(4, 4)
