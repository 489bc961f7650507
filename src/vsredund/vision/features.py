"""Image-point features: normalised coordinates of the target's corners and their interaction matrix.

Pure numpy. Features are s = (x0, y0, x1, y1, …) with x = X/Z, y = Y/Z in the camera frame
(vision convention: x right, y down, z forward). The error is e = s − s*.
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

MIN_DEPTH_M = 1e-6  # a point closer than this (or behind the camera) has no projection


class DepthMode(StrEnum):
    """Which interaction matrix the task Jacobian uses (the three choices of ViSP's vpServo)."""

    CURRENT = "current"  # L_s(s, Z): current features, current depths (vpServo::CURRENT)
    DESIRED = "desired"  # L_s(s*, Z*): desired features and depths, constant (vpServo::DESIRED)
    MEAN = "mean"  # ½ (L_s(s, Z) + L_s(s*, Z*))   (vpServo::MEAN)


def square_corners(side_m: float) -> NDArray[np.float64]:
    """The target's four corners in its own frame (4×3), in the order used everywhere in vsredund:
    (−a, −a), (a, −a), (a, a), (−a, a) with a = side/2, on the plane z = 0 (ViSP's 4-point tutorial order)."""
    a = side_m / 2.0
    return np.array([[-a, -a, 0.0], [a, -a, 0.0], [a, a, 0.0], [-a, a, 0.0]])


def project_points(
    T_cam_target: NDArray[np.float64], points_target: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Normalised coordinates s (2N, interleaved x, y) and depths Z (N, m) of target points in the camera.

    Each point p_target maps to p_cam = R p_target + t (R, t of T_cam_target), then x = X/Z, y = Y/Z; on
    Python floats, since for the target's four points that is a few times faster than the same expression
    on 4×3 numpy arrays (each numpy call costs more than the arithmetic). Raises ValueError when a point is
    at or behind the camera plane (Z ≤ MIN_DEPTH_M) or not finite: the caller stops the run with that reason
    rather than sending a command computed from a meaningless s.
    """
    (r00, r01, r02, tx), (r10, r11, r12, ty), (r20, r21, r22, tz) = T_cam_target[:3].tolist()
    s: list[float] = []
    depths: list[float] = []
    in_front = True
    for px, py, pz in points_target.tolist():
        x_cam = r00 * px + r01 * py + r02 * pz + tx
        y_cam = r10 * px + r11 * py + r12 * pz + ty
        z_cam = r20 * px + r21 * py + r22 * pz + tz
        depths.append(z_cam)
        # `not z > bound` also catches a NaN depth; one isfinite on the sum catches any inf or NaN coordinate
        # (a sum of finite ones overflows only beyond 1e308 m, a target lost as surely)
        if not (z_cam > MIN_DEPTH_M and math.isfinite(x_cam + y_cam + z_cam)):
            in_front = False  # no division by a zero depth; the error lists every depth
            continue
        s += (x_cam / z_cam, y_cam / z_cam)
    Z = np.array(depths)
    if not in_front:
        raise ValueError(f"target point behind or on the camera plane (depths {Z} m)")
    return np.array(s), Z


def interaction_matrix(s: NDArray[np.float64], Z: NDArray[np.float64]) -> NDArray[np.float64]:
    """L_s (2N×6) of N image points: ṡ = L_s v for the camera twist v = (v, ω) in the camera frame.

    For one point (x, y) at depth Z (Chaumette & Hutchinson 2006, eq 11):
        [ −1/Z   0    x/Z   xy      −(1+x²)   y ]
        [  0   −1/Z   y/Z   1+y²    −xy      −x ]
    Built row by row on Python floats into one flat list: for the four points of the target this is several
    times faster than twelve strided numpy assignments (or a list of row tuples), and it reads as the formula.
    """
    entries: list[float] = []
    xy = s.tolist()
    for x, y, depth in zip(xy[0::2], xy[1::2], Z.tolist(), strict=True):
        inv_Z = 1.0 / depth
        entries += (-inv_Z, 0.0, x * inv_Z, x * y, -(1.0 + x * x), y)
        entries += (0.0, -inv_Z, y * inv_Z, 1.0 + y * y, -x * y, -x)
    return np.array(entries).reshape(-1, 6)


def feature_jacobian(
    mode: DepthMode,
    s: NDArray[np.float64],
    Z: NDArray[np.float64],
    L_desired: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The interaction matrix the controller uses under `mode`; `L_desired` = L_s(s*, Z*), computed once."""
    if mode is DepthMode.DESIRED:
        return L_desired
    L_current = interaction_matrix(s, Z)
    if mode is DepthMode.CURRENT:
        return L_current
    return 0.5 * (L_current + L_desired)
