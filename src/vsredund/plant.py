"""The contract between the servo loop and a plant, so that free camera and arms share one loop.

A plant owns its simulator state; the loop only sees plain arrays. ``measure`` returns what a camera
and the robot's encoders give this iteration; ``apply`` sends a joint velocity for one period. Either
raises :class:`ServoStop` when the run cannot continue safely (target lost or behind the camera, a
joint limit about to be crossed, …): the loop then sends nothing more, calls the plant's optional
``halt()`` (command zero velocity to the low-level controller), and records the reason.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Measurement:
    s: NDArray[np.float64]  # features, normalised image coordinates (2N)
    Z: NDArray[np.float64]  # depths used for the interaction matrix (N, m)
    q: NDArray[np.float64] | None  # joint positions (rad); None for the free camera
    J_cam: NDArray[np.float64] | None  # 6×n camera Jacobian in the camera frame; None for the free camera
    image: NDArray[np.uint8] | None = None  # the camera frame the features came from, when rendered
    corners_px: NDArray[np.float64] | None = None  # detected corners (4×2 px), when rendered


@dataclass(frozen=True)
class Applied:
    twist_cam: NDArray[np.float64]  # camera twist actually applied over the period (m/s, rad/s)
    qdot: NDArray[np.float64]  # joint velocity actually applied (= twist for the free camera)
    scale: float  # saturation factor applied to the whole command (1 when not saturated)


class Plant(Protocol):
    n_dof: int

    def measure(self) -> Measurement: ...

    def apply(self, qdot: NDArray[np.float64], dt_s: float) -> Applied: ...


def saturation_scale(
    twist_cam: NDArray[np.float64], max_linear_speed: float | None, max_angular_speed_rad: float | None
) -> float:
    """Factor in (0, 1] that brings ‖v‖ ≤ max_linear_speed and ‖ω‖ ≤ max_angular_speed, keeping the direction."""
    scale = 1.0
    if max_linear_speed is not None:
        speed = float(np.linalg.norm(twist_cam[:3]))
        if speed > max_linear_speed:
            scale = max_linear_speed / speed
    if max_angular_speed_rad is not None:
        speed = float(np.linalg.norm(twist_cam[3:]))
        if speed > max_angular_speed_rad:
            scale = min(scale, max_angular_speed_rad / speed)
    return scale
