"""The ideal free-flying camera: the state is the target pose in the camera frame, T_cam_target.

The camera moves by the exponential map of the commanded twist held constant over dt (as ViSP's
vpSimulatorCamera does): T_world_cam ← T_world_cam · exp(v dt), hence T_cam_target ← exp(v dt)⁻¹ · T_cam_target.
Its world frame is the target's: T_world_target = I.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vsredund.errors import ServoStop
from vsredund.plant import Applied, Measurement, PlantInfo, PlantReport, saturation_scale
from vsredund.spatial import exp_se3
from vsredund.vision.features import project_points

__all__ = ["FreeCamera"]


class FreeCamera:
    n_dof = 6

    def __init__(
        self,
        T_cam_target: NDArray[np.float64],
        corners_target: NDArray[np.float64],
        max_linear_speed: float | None = None,
        max_angular_speed_rad: float | None = None,
    ) -> None:
        self.T_cam_target = np.array(T_cam_target, dtype=np.float64)
        self.corners_target = corners_target
        self.max_linear_speed = max_linear_speed
        self.max_angular_speed_rad = max_angular_speed_rad
        self._saturates = max_linear_speed is not None or max_angular_speed_rad is not None

    def info(self) -> PlantInfo:
        return PlantInfo(n_dof=self.n_dof, corners_target_m=self.corners_target, T_world_target=np.eye(4))

    def measure(self) -> Measurement:
        try:
            s, Z = project_points(self.T_cam_target, self.corners_target)
        except ValueError as exc:
            raise ServoStop(f"target lost ({exc})") from None
        # apply() replaces self.T_cam_target (never mutates it), so the measurement may keep a reference
        return Measurement(s, Z, self.T_cam_target)  # s, Z, T_cam_target; no joints, no image

    def apply(self, qdot: NDArray[np.float64], dt_s: float) -> Applied:
        # no bound configured (the paper's cases): nothing to saturate, no helper call
        scale = saturation_scale(qdot, self.max_linear_speed, self.max_angular_speed_rad) if self._saturates else 1.0
        twist = qdot * scale if scale < 1.0 else qdot
        # exp(v dt)⁻¹ = exp(−v dt): one closed-form exponential instead of an exponential and an inverse;
        # ndarray.dot is the product of @ at half its cost on 4×4 matrices
        self.T_cam_target = exp_se3(twist, -dt_s).dot(self.T_cam_target)
        return Applied(twist, twist, scale)  # twist_cam, qdot (the same for the free camera), scale

    def halt(self) -> None:
        """Nothing to brake: the ideal camera moves only when a twist is applied."""

    def report(self) -> PlantReport:
        return PlantReport()
