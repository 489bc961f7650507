"""Occlusion avoidance as a secondary task: keep an occluder's image away from the image points.

The occluder is a disc of radius r whose centre C = (X_c, Y_c, Z_c) is known in the camera frame (its
geometry is known to the task; the detector still reports the truth, see vision/rendered.py). Its image is
the circle of centre c = (X_c/Z_c, Y_c/Z_c) and radius ρ = r/Z_c in normalised coordinates: exact for a disc
parallel to the image plane, first order when it tilts. The margin of image point p_j (a feature, depth Z_j)
is the distance from the circle to the point, in pixels (f the focal length in px)::

    m_j = f · (‖p_j − c‖ − ρ)          (≤ 0: the point is covered)

Its interaction matrix, ṁ_j = L_m,j · v for the camera twist v = (v, ω) in the camera frame, follows from
the point interaction matrix L(x, y, Z) (Chaumette & Hutchinson 2006, eq 11; vision/features.py) for both
p_j and c (C is fixed in the world), and from Ż_c = −v_z − Z_c(ω_x y_c − ω_y x_c) for ρ̇ = −r Ż_c / Z_c²::

    L_m,j = f · ( n_jᵀ (L(p_j, Z_j) − L(c, Z_c)) − [0, 0, ρ/Z_c, ρ y_c, −ρ x_c, 0] ),   n_j = (p_j − c)/‖p_j − c‖

and, through the camera Jacobian, ṁ = L_m J_cam q̇ + drift: the
:class:`~vsredund.control.context.ImageMargins` (pixels). A moving
occluder (velocity u = Ċ in the camera frame, the camera held still) adds the drift
ṁ_j = f · (−n_jᵀ ċ − ρ̇) with ċ = (u_xy − c u_z)/Z_c and ρ̇ = −ρ u_z/Z_c. The task is the obstacle
task's band law (control/obstacles.py) on these margins: zero while every margin is above ``margin_safe_px``,
smooth inside the band, the main task's approach cancelled at the stop point, a push back below
``margin_critical_px``; the gains account for the projector (eq 1: the controller applies P·g), so under
P_e of a full-rank 6-DOF visual task (J_cam P_e = 0) nothing can be done, and nothing is forced. Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vsredund.control.context import ImageMargins
from vsredund.control.linalg import as_matrix, as_vector
from vsredund.control.obstacles import ObstacleAvoidance
from vsredund.control.secondary import TaskContext

__all__ = ["OcclusionAvoidance", "min_margin", "occluder_in_view", "occlusion_image_margins", "occlusion_margins"]

_MIN_DEPTH_M = 1e-6  # the occluder's centre must be in front of the camera for its image to exist
# Above this normalised image radius (r/Z_c, 45°) the disc is beside the camera, not in front of it: the
# circle r/Z_c around c no longer describes its image (it grows without bound as Z_c → 0, while the disc
# leaves the field of view), so it is not counted as in view.
_MAX_IMAGE_RADIUS = 1.0


def occluder_in_view(
    center_cam_m: NDArray[np.float64], radius_m: float, focal_px: float, width_px: int, height_px: int
) -> bool:
    """Whether the disc can hide part of the image: in front of the camera, its image circle (radius below
    45°, where the model holds) overlapping the image rectangle (principal point at its centre)."""
    Z_c = float(center_cam_m[2])
    if not Z_c > _MIN_DEPTH_M or radius_m / Z_c > _MAX_IMAGE_RADIUS:
        return False
    rho_px = focal_px * radius_m / Z_c
    u, v = focal_px * float(center_cam_m[0]) / Z_c, focal_px * float(center_cam_m[1]) / Z_c
    return abs(u) < width_px / 2.0 + rho_px and abs(v) < height_px / 2.0 + rho_px


def _point_rows(x: float, y: float, inv_Z: float) -> NDArray[np.float64]:
    """L (2×6) of one image point (x, y) at depth 1/inv_Z (Chaumette & Hutchinson 2006, eq 11)."""
    return np.array(
        [
            [-inv_Z, 0.0, x * inv_Z, x * y, -(1.0 + x * x), y],
            [0.0, -inv_Z, y * inv_Z, 1.0 + y * y, -x * y, -x],
        ]
    )


def occlusion_margins(
    s: NDArray[np.float64],
    Z_m: NDArray[np.float64],
    center_cam_m: NDArray[np.float64],
    radius_m: float,
    focal_px: float,
    velocity_cam_m_s: NDArray[np.float64] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(m [px], L_m [px per unit twist], drift [px/s]): each feature's margin to the occluder's image, its
    N×6 rows and the part of ṁ due to the occluder's own motion (zeros for a static one).

    ``s`` the 2N normalised features (x0, y0, x1, …), ``Z_m`` their N depths, ``center_cam_m`` the disc's
    centre in the camera frame, ``radius_m`` its radius, ``focal_px`` the focal length in pixels,
    ``velocity_cam_m_s`` the occluder's velocity expressed in the camera frame (None: static)."""
    s = as_vector(s, "s")
    n_points = s.shape[0] // 2
    Z_m = as_vector(Z_m, "Z_m", n_points)
    C = as_vector(center_cam_m, "center_cam_m", 3)
    if not C[2] > _MIN_DEPTH_M:
        raise ValueError(f"the occluder's centre must be in front of the camera (Z_c > 0), got Z_c = {C[2]} m")
    if not (radius_m > 0.0 and focal_px > 0.0):
        raise ValueError(f"radius_m and focal_px must be > 0, got {radius_m!r} and {focal_px!r}")
    inv_Zc = 1.0 / float(C[2])
    xc, yc = float(C[0]) * inv_Zc, float(C[1]) * inv_Zc
    rho = radius_m * inv_Zc
    L_c = _point_rows(xc, yc, inv_Zc)
    grad_rho = np.array([0.0, 0.0, rho * inv_Zc, rho * yc, -rho * xc, 0.0])
    p = s.reshape(n_points, 2)
    offset = p - (xc, yc)
    dist = np.linalg.norm(offset, axis=1)
    # the direction away from the centre; undefined on it (a point at the very centre): any unit vector
    normal = np.divide(offset, dist[:, None], out=np.tile([1.0, 0.0], (n_points, 1)), where=dist[:, None] > 0.0)
    rows = np.empty((n_points, 6))
    for j in range(n_points):
        L_j = _point_rows(float(p[j, 0]), float(p[j, 1]), 1.0 / float(Z_m[j]))
        rows[j] = normal[j] @ (L_j - L_c) - grad_rho
    drift = np.zeros(n_points)
    if velocity_cam_m_s is not None:
        u = as_vector(velocity_cam_m_s, "velocity_cam_m_s", 3)
        c_dot = (u[:2] - np.array([xc, yc]) * u[2]) * inv_Zc
        rho_dot = -rho * u[2] * inv_Zc
        drift = -(normal @ c_dot) - rho_dot
    return focal_px * (dist - rho), focal_px * rows, focal_px * drift


def occlusion_image_margins(
    s: NDArray[np.float64],
    Z_m: NDArray[np.float64],
    center_cam_m: NDArray[np.float64],
    radius_m: float,
    focal_px: float,
    J_cam: NDArray[np.float64],
    velocity_cam_m_s: NDArray[np.float64] | None = None,
) -> ImageMargins:
    """The margins [px] with their rows: ṁ = (L_m J_cam)·q̇ + drift."""
    margin_px, L_m, drift = occlusion_margins(s, Z_m, center_cam_m, radius_m, focal_px, velocity_cam_m_s)
    J_cam = as_matrix(J_cam, "J_cam", rows=6)
    return ImageMargins(
        margin_px=margin_px,
        margin_jacobian=L_m @ J_cam,
        drift_px_s=drift,
        labels=tuple(f"feature {j} and the occluder" for j in range(margin_px.shape[0])),
    )


def min_margin(occlusion: ImageMargins | None) -> float | None:
    """Smallest margin [px] of one measurement (None without an occluder in view)."""
    if occlusion is None or occlusion.margin_px.size == 0:
        return None
    return float(occlusion.margin_px.min())


@dataclass(frozen=True, eq=False)
class OcclusionAvoidance:
    """g keeping every feature's margin to the occluder's image above ``margin_critical_px`` (see module).

    Parameters: ``margin_safe_px`` > ``margin_critical_px`` > 0 (px); ``lambda_tune``, ``recovery_gain_per_s``
    and ``pivot_floor`` as for :class:`vsredund.control.obstacles.ObstacleAvoidance`.
    """

    margin_safe_px: float
    margin_critical_px: float
    lambda_tune: float = 0.7
    recovery_gain_per_s: float = 1.0
    pivot_floor: float = 1e-2

    def __post_init__(self) -> None:
        if not (0.0 < float(self.margin_critical_px) < float(self.margin_safe_px) < np.inf):
            raise ValueError(
                "0 < margin_critical_px < margin_safe_px < inf is required, got "
                f"margin_critical_px={self.margin_critical_px!r}, margin_safe_px={self.margin_safe_px!r}"
            )
        # the band law itself, in pixels (its own checks name the other parameters)
        object.__setattr__(
            self,
            "_band",
            ObstacleAvoidance(
                self.margin_safe_px,
                self.margin_critical_px,
                lambda_tune=self.lambda_tune,
                recovery_gain_per_s=self.recovery_gain_per_s,
                pivot_floor=self.pivot_floor,
            ),
        )

    @property
    def band(self) -> ObstacleAvoidance:
        """The band law on margins in pixels (its d_safe/d_critical are margin_safe_px/margin_critical_px)."""
        band: ObstacleAvoidance = self.__dict__["_band"]
        return band

    def joint_velocity(self, ctx: TaskContext) -> NDArray[np.float64]:
        """g [rad/s, before projection]: zero while every margin is above margin_safe_px."""
        return self.band.velocity_for(ctx.occlusion, ctx)
