"""One context for every part of an iteration: what the plant measured, the arm's kinematics, k and dt.

The loop builds one :class:`Context` per iteration and hands the same value to the feature task, the
controller and (through :class:`vsredund.control.TaskContext`) every secondary task, so that a part needing a
new input reads it from the context instead of growing a positional argument. The control layer does not
import the plant: :class:`Sensed` is what it reads of a measurement, and :class:`vsredund.plant.Measurement`
is one (structurally).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from vsredund.spatial import inverse

__all__ = ["Context", "ImageMargins", "Proximity", "Sensed", "Sensing"]


@dataclass(frozen=True)
class Proximity:
    """Distances from the robot to the obstacles near it, as the plant measured them (pairs i = 1..m).

    For pair i (one robot geom, one obstacle) the distance d_i changes as ḋ_i = a_i·q̇ + drift_i, with
    a_i = n_iᵀ J_i: n_i the unit normal from the obstacle's nearest point to the robot's, J_i the 3×n
    Jacobian of the robot's nearest point (world frame), drift_i = −n_iᵀ v_obstacle_i.
    """

    distance_m: NDArray[np.float64]  # m, signed (≤ 0: touching)
    distance_jacobian: NDArray[np.float64]  # m×n rows a_i [m/rad]
    drift_m_s: NDArray[np.float64]  # m, the obstacles' own contribution to ḋ [m/s]
    labels: tuple[str, ...] = ()  # "link / obstacle #k" per pair, for messages


@dataclass(frozen=True)
class ImageMargins:
    """The occluder's image against the features, as the plant measured it (one margin per feature j), in
    pixels: m_j > 0 clear, ≤ 0 the feature is covered. It changes as ṁ_j = b_j·q̇ + drift_j (control/occlusion.py
    builds it, from the disc's image as a circle of radius r/Z_c)."""

    margin_px: NDArray[np.float64]  # px, signed
    margin_jacobian: NDArray[np.float64]  # rows b_j [px/rad] (the free camera: [px/(m or rad)] per twist entry)
    drift_px_s: NDArray[np.float64]  # px/s, the occluder's own motion's contribution to ṁ
    labels: tuple[str, ...] = ()  # "feature j and the occluder", for messages


class Sensed(Protocol):
    """What the control layer reads of one measurement (units in the names: poses 4×4 ``T_a_b``, q in rad)."""

    @property
    def q(self) -> NDArray[np.float64] | None: ...  # joint positions [rad]; None for the free camera

    @property
    def J_cam(self) -> NDArray[np.float64] | None: ...  # 6×n camera Jacobian (camera frame); None: free camera

    @property
    def T_cam_target(self) -> NDArray[np.float64] | None: ...  # the target in the camera frame

    @property
    def T_world_cam(self) -> NDArray[np.float64] | None: ...  # None where the world is the target frame

    @property
    def proximity(self) -> Proximity | None: ...  # robot–obstacle distances [m], where there are obstacles

    @property
    def occlusion(self) -> ImageMargins | None: ...  # occluder–feature image margins [px], when in view


class Sensing(NamedTuple):
    """A measurement made of plain arrays, for calling a controller outside the loop (tests, notebooks)."""

    q: NDArray[np.float64] | None = None
    J_cam: NDArray[np.float64] | None = None
    T_cam_target: NDArray[np.float64] | None = None
    T_world_cam: NDArray[np.float64] | None = None
    proximity: Proximity | None = None
    occlusion: ImageMargins | None = None


class Context(NamedTuple):
    """Iteration k as every part sees it. Made once per iteration: a NamedTuple, the fields read directly."""

    measurement: Sensed
    # the arm's kinematics (vsredund.robot.ArmKinematics: point_jacobians, camera_pose, ...) for tasks that need
    # a point or frame Jacobian; None on the free camera
    kinematics: Any = None
    k: int = 0  # the iteration
    dt_s: float = 0.0  # the control period [s]

    @classmethod
    def of(cls, **arrays: Any) -> Context:
        """A context from plain arrays (the fields of :class:`Sensing`): ``Context.of(q=q, J_cam=J_cam)``."""
        return cls(Sensing(**arrays))

    @property
    def q(self) -> NDArray[np.float64] | None:
        return self.measurement.q

    @property
    def J_cam(self) -> NDArray[np.float64] | None:
        return self.measurement.J_cam

    @property
    def proximity(self) -> Proximity | None:
        return self.measurement.proximity

    @property
    def occlusion(self) -> ImageMargins | None:
        return self.measurement.occlusion

    @property
    def T_cam_target(self) -> NDArray[np.float64] | None:
        return self.measurement.T_cam_target

    @property
    def T_world_cam(self) -> NDArray[np.float64] | None:
        """The camera in the world; where the plant's world is the target frame (the free camera), computed
        as T_cam_target⁻¹ when first asked (the loop never asks)."""
        T = self.measurement.T_world_cam
        if T is None and self.measurement.T_cam_target is not None:
            return inverse(self.measurement.T_cam_target)
        return T
