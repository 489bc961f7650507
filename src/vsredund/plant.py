"""The contract between the servo loop and a plant, so that free camera and arms share one loop.

A plant owns its simulator state; the loop and its observers only see plain values: ``info()`` once (what
the plant is: joints and limits, the target, the camera, link geometry), ``measure()`` every iteration (what
a camera and the robot's encoders give, with the true poses for recorders), ``apply()`` a joint velocity for
one period, ``halt()`` on a safe stop (zero velocity to the low-level controller) and ``report()`` at the end
(plant-specific metrics and events). ``measure``/``apply`` raise :class:`vsredund.errors.ServoStop` when the
run cannot continue safely (target lost or behind the camera, a joint limit about to be crossed, ...).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # types only: the contract depends on neither the vision nor the control layer at run time
    from vsredund.control.context import ImageMargins, Proximity
    from vsredund.vision.camera import PinholeCamera

__all__ = [
    "Applied",
    "JointInfo",
    "LinkGeometry",
    "LinkMesh",
    "Measurement",
    "Plant",
    "PlantInfo",
    "PlantReport",
    "saturation_scale",
]


class Measurement(NamedTuple):
    """What the plant gives at one iteration (made every iteration: a NamedTuple, immutable and several
    times cheaper to build than a frozen dataclass)."""

    s: NDArray[np.float64]  # features, normalised image coordinates (2N)
    Z: NDArray[np.float64]  # depths used for the interaction matrix (N, m)
    T_cam_target: NDArray[np.float64]  # true target pose in the camera frame (4×4), for recorders and truth
    q: NDArray[np.float64] | None = None  # joint positions (rad); None for the free camera
    J_cam: NDArray[np.float64] | None = None  # 6×n camera Jacobian in the camera frame; None: free camera
    # T_world_cam (4×4): None where the plant's world *is* the target frame (the free camera), so that
    # T_world_cam = T_cam_target⁻¹ is only computed by an observer that wants it
    T_world_cam: NDArray[np.float64] | None = None
    image: NDArray[np.uint8] | None = None  # the camera frame the features came from, when rendered
    corners_px: NDArray[np.float64] | None = None  # detected corners (4×2 px), when rendered
    proximity: Proximity | None = None  # robot–obstacle distances and their Jacobians, where there are obstacles
    occlusion: ImageMargins | None = None  # the occluder's image margins to the features [px], when one is in view


class Applied(NamedTuple):
    """What the plant did with one command (made every iteration, hence a NamedTuple)."""

    twist_cam: NDArray[np.float64]  # camera twist actually applied over the period (m/s, rad/s)
    qdot: NDArray[np.float64]  # joint velocity actually applied (= twist for the free camera)
    scale: float  # saturation factor applied to the whole command (1 when not saturated)


@dataclass(frozen=True)
class JointInfo:
    names: tuple[str, ...]
    q_min_rad: NDArray[np.float64]
    q_max_rad: NDArray[np.float64]
    qdot_max_rad_s: NDArray[np.float64]


@dataclass(frozen=True)
class LinkMesh:
    """One triangle mesh of a robot link, for 3-D views."""

    link: str  # URDF link name
    vertices: NDArray[np.float64]  # V×3 [m], geom frame
    faces: NDArray[np.int64]  # F×3 vertex indices, counter-clockwise seen from outside
    T_link_mesh: NDArray[np.float64]  # 4×4 geom pose in the link frame
    rgb: tuple[int, int, int]  # 0–255


class LinkGeometry(Protocol):
    """The robot's links for 3-D views: meshes once, link poses per configuration."""

    def meshes(self) -> Sequence[LinkMesh]: ...

    def poses(self, q: NDArray[np.float64]) -> Mapping[str, NDArray[np.float64]]:
        """T_world_link (4×4) of every link that has a mesh, at joint positions q."""
        ...


@dataclass(frozen=True)
class PlantInfo:
    """What a plant is, for the loop's recorders (asked once, before the run)."""

    n_dof: int
    corners_target_m: NDArray[np.float64]  # N×3 target points in the target frame
    T_world_target: NDArray[np.float64]  # 4×4; the identity for the free camera (its world is the target frame)
    camera: PinholeCamera | None = None  # the wrist camera's intrinsics where the plant has one (arms)
    joints: JointInfo | None = None  # None for the free camera
    links: LinkGeometry | None = None  # None where the plant has no link geometry
    occluder: bool = False  # an occluder may come into view: the trajectory gets its margin column


@dataclass(frozen=True)
class PlantReport:
    """Plant-specific results at the end of a run: extra metrics (metrics.json keys) and events."""

    metrics: Mapping[str, float | int] = field(default_factory=dict)
    events: tuple[str, ...] = ()


class Plant(Protocol):
    def info(self) -> PlantInfo: ...

    def measure(self) -> Measurement: ...

    def apply(self, qdot: NDArray[np.float64], dt_s: float) -> Applied: ...

    def halt(self) -> None:
        """Command zero velocity to the low-level controller (a safe stop); a no-op where there is none."""
        ...

    def report(self) -> PlantReport: ...


def saturation_scale(
    twist_cam: NDArray[np.float64], max_linear_speed: float | None, max_angular_speed_rad: float | None
) -> float:
    """Factor in (0, 1] that brings ‖v‖ ≤ max_linear_speed and ‖ω‖ ≤ max_angular_speed, keeping the direction."""
    # √(x·x) is what np.linalg.norm computes for a vector, to the bit, without its generic dispatch (the free
    # camera calls this every iteration once a bound is configured)
    scale = 1.0
    if max_linear_speed is not None:
        v = twist_cam[:3]
        speed = math.sqrt(v.dot(v))
        if speed > max_linear_speed:
            scale = max_linear_speed / speed
    if max_angular_speed_rad is not None:
        w = twist_cam[3:]
        speed = math.sqrt(w.dot(w))
        if speed > max_angular_speed_rad:
            scale = min(scale, max_angular_speed_rad / speed)
    return scale
