"""Scene events: what happens in an arm's scene during a run by the scenario's script, not by the loop (today:
an occluder disc entering the view, standing or moving). The simulator plays them, one frame per control
period, before the wrist image is rendered; nothing else writes the scene (DESIGN.md: one owner of the
simulator state), and the feature source only renders and detects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["OccluderEntry", "OccluderScene", "OccluderWorld"]

# The occluder of [vision] occluder_at enters half-way between the camera and corner 0 of the square, on their
# line of sight, with a radius that covers 0.3 × the square's side in the image around that corner: the target
# is cut, not hidden.
_OCCLUDER_FRACTION_OF_DISTANCE = 0.5
_OCCLUDER_IMAGE_RADIUS_PER_SIDE = 0.3

OccluderWorld = tuple[NDArray[np.float64], float, NDArray[np.float64]]  # centre [m], radius [m], velocity [m/s]


class OccluderScene(Protocol):
    """What an occluder event needs of the simulator (:class:`vsredund.sim.mujoco.MujocoArm` is one)."""

    def camera_pose(self) -> NDArray[np.float64]: ...

    def place_occluder(
        self, center_world: NDArray[np.float64], normal_world: NDArray[np.float64], radius_m: float
    ) -> None: ...


@dataclass
class OccluderEntry:
    """The disc enters at frame ``frame``: the scenario's disc ``disc`` = (centre [m], face normal, radius [m])
    in the world, translated from then on at ``velocity_world_m_s`` (one frame per ``dt_s``); or, without a
    disc, on the line of sight from the camera to the target's corner 0 (``corners_target[0]``, target frame)."""

    frame: int
    corners_target: NDArray[np.float64]  # N×3 [m], the square's corners in the target frame
    disc: tuple[NDArray[np.float64], NDArray[np.float64], float] | None = None
    velocity_world_m_s: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    dt_s: float = 0.0
    world: OccluderWorld | None = None  # where it is once it has entered

    def play(self, scene: OccluderScene, frame: int, T_cam_target: NDArray[np.float64]) -> None:
        """The event at `frame`, with the target's true pose in the camera then (the line-of-sight entry)."""
        if frame == self.frame:
            if self.disc is None:
                self._enter_line_of_sight(scene, T_cam_target)
            else:
                self._move_disc(scene, frame)
        elif self.disc is not None and self.world is not None and self.velocity_world_m_s.any():
            self._move_disc(scene, frame)

    def _move_disc(self, scene: OccluderScene, frame: int) -> None:
        """The scenario's disc at this frame: its entry pose, translated since then at its velocity."""
        assert self.disc is not None
        center0, normal, radius = self.disc
        elapsed_s = (frame - self.frame) * self.dt_s
        center = np.asarray(center0, dtype=np.float64) + self.velocity_world_m_s * elapsed_s
        scene.place_occluder(center, normal, radius)
        self.world = (center, float(radius), self.velocity_world_m_s)

    def _enter_line_of_sight(self, scene: OccluderScene, T_cam_target: NDArray[np.float64]) -> None:
        T_world_cam = scene.camera_pose()
        camera_world = T_world_cam[:3, 3]
        T_world_target = T_world_cam @ T_cam_target
        corner_world = T_world_target[:3, :3] @ self.corners_target[0] + T_world_target[:3, 3]
        to_camera = camera_world - corner_world
        center = corner_world + _OCCLUDER_FRACTION_OF_DISTANCE * to_camera
        side_m = float(np.linalg.norm(self.corners_target[1] - self.corners_target[0]))
        # same angular size: radius / (distance to the camera) = 0.3 side / (distance of the corner)
        radius = _OCCLUDER_IMAGE_RADIUS_PER_SIDE * side_m * (1.0 - _OCCLUDER_FRACTION_OF_DISTANCE)
        scene.place_occluder(center, to_camera, radius)
        self.world = (center, radius, np.zeros(3))
