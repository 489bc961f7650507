"""RobotDescription: what the bundled models/<name>/robot.toml says about one arm, validated once at load time.

The file is the single source of the camera mount T_flange_cam for both Pinocchio and MuJoCo, so a
mismatch between the two simulators can only come from the URDF parsers, which the agreement test checks.
Every error names the file and the key, so a broken model fails at load time, not halfway through a run.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vsredund.errors import ModelError
from vsredund.robot.paths import default_scene, example_robot_data_dir, robot_file
from vsredund.spatial import pose_from_vector


@dataclass(frozen=True)
class RobotDescription:
    """One arm with its wrist camera. Poses are 4×4 (``T_a_b``: frame b in frame a); angles in rad."""

    name: str
    source: Path  # the robot.toml this came from, for error messages
    urdf_path: Path  # absolute
    scene_path: Path  # absolute MJCF environment (floor, lights, target board)
    flange_frame: str  # URDF link carrying the camera
    locked_joints: tuple[tuple[str, float], ...]  # (joint name, frozen value [m or rad])
    T_flange_cam: NDArray[np.float64]  # camera (vision convention) in the flange frame
    q_home: NDArray[np.float64]  # [rad], camera looking at the default target
    T_world_target: NDArray[np.float64]  # default target board pose
    target_side_m: float  # default side of the black square
    # the arm's joint-velocity interface overcomes the URDF's joint damping and dry friction itself (as a real
    # servo with integral action does), so the simulated servo does not meet them: MuJoCo gets them as 0
    servo_compensates_friction: bool = False


def load_description(name_or_path: str | Path) -> RobotDescription:
    """Load the bundled ``models/<name>/robot.toml`` (a robot name such as "panda") or an explicit robot.toml
    path (its ``scene`` is then relative to that file's folder)."""
    path = Path(name_or_path)
    if path.suffix != ".toml":
        path = robot_file(str(name_or_path))
    try:
        with path.open("rb") as f:
            doc = tomllib.load(f)
    except OSError as exc:
        raise ModelError(f"{path}: cannot read: {exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ModelError(f"{path}: not valid TOML: {exc}") from exc
    r = _Reader(path, doc)

    urdf = r.string("urdf")
    # a URDF of the robot's own folder, else one of example-robot-data (whose meshes it then uses in place)
    urdf_path = next((p for p in (path.parent / urdf, example_robot_data_dir() / urdf) if p.is_file()), None)
    if urdf_path is None:
        raise ModelError(
            f"{path}: key 'urdf': {urdf!r} is neither in the robot's folder {path.parent} nor in "
            f"example-robot-data ({example_robot_data_dir()})"
        )
    # scene.xml is optional: without it the robot stands in the shared environment (floor, lights, board)
    scene_path = path.parent / r.string("scene") if r.has("scene") else default_scene()
    if not scene_path.is_file():
        raise ModelError(f"{path}: key 'scene': {scene_path} does not exist")
    locked = r.table("locked_joints")
    for joint, value in locked.items():
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise ModelError(f"{path}: key 'locked_joints.{joint}': expected a number, got {value!r}")
    return RobotDescription(
        name=r.string("name"),
        source=path,
        urdf_path=urdf_path,
        scene_path=scene_path,
        flange_frame=r.string("flange_frame"),
        locked_joints=tuple((str(k), float(v)) for k, v in locked.items()),
        T_flange_cam=pose_from_vector(
            np.concatenate([r.vector("camera_mount.translation_m", 3), r.vector("camera_mount.thetau_deg", 3)])
        ),
        q_home=r.vector("home.q_rad"),
        T_world_target=pose_from_vector(r.vector("target.pose", 6)),
        target_side_m=r.positive("target.side_m"),
        servo_compensates_friction=r.boolean("servo_compensates_friction")
        if r.has("servo_compensates_friction")
        else False,
    )


class _Reader:
    """Typed access to dotted keys of one TOML document, raising ModelError that names file and key."""

    def __init__(self, path: Path, doc: dict[str, Any]) -> None:
        self._path, self._doc = path, doc

    def _get(self, key: str) -> Any:
        node: Any = self._doc
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise ModelError(f"{self._path}: missing key {key!r}")
            node = node[part]
        return node

    def _fail(self, key: str, expected: str, value: Any) -> ModelError:
        return ModelError(f"{self._path}: key {key!r}: expected {expected}, got {value!r}")

    def has(self, key: str) -> bool:
        try:
            self._get(key)
        except ModelError:
            return False
        return True

    def string(self, key: str) -> str:
        value = self._get(key)
        if not isinstance(value, str) or not value:
            raise self._fail(key, "a non-empty string", value)
        return value

    def table(self, key: str) -> dict[str, Any]:
        value = self._get(key)
        if not isinstance(value, dict):
            raise self._fail(key, "a table", value)
        return value

    def vector(self, key: str, size: int | None = None) -> NDArray[np.float64]:
        value = self._get(key)
        ok = isinstance(value, list) and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        if not ok or (size is not None and len(value) != size) or not np.all(np.isfinite(value)):
            raise self._fail(key, f"a list of {size or 'some'} finite numbers", value)
        return np.array(value, dtype=np.float64)

    def boolean(self, key: str) -> bool:
        value = self._get(key)
        if not isinstance(value, bool):
            raise self._fail(key, "true or false", value)
        return value

    def positive(self, key: str) -> float:
        value = self._get(key)
        if not isinstance(value, int | float) or isinstance(value, bool) or not value > 0:
            raise self._fail(key, "a positive number", value)
        return float(value)
