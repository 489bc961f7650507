"""What a scenario servoes, `plant = ...`: the free camera, a bundled robot, or a robot folder of your own.

Robots are data: a robot is a folder holding ``robot.toml`` (URDF, flange frame, camera mount, home
configuration, default target; :mod:`vsredund.robot.description`) and, optionally, its MuJoCo environment
``scene.xml``. The bundled ones are the folders of ``vsredund/data/models/``, named by their folder; a folder
anywhere else is named by its path. One rule tells the two apart, so that neither can shadow the other: a
value that looks like a path (it holds a ``/``, or starts with ``.`` or ``~``) is a folder; any other value is
``"free-camera"`` or a bundled robot's name. A relative folder in a scenario file is relative to that file's
folder (the loader resolves it), in code relative to the working directory.
"""

from __future__ import annotations

import os
from functools import cache
from pathlib import Path
from typing import Any

from vsredund.config.convert import ConfigError
from vsredund.resources import ROBOT_FILE, available_robots, models_dir

__all__ = ["ARM_ONLY", "FREE_CAMERA", "PlantRef", "looks_like_path", "to_plant"]

FREE_CAMERA = "free-camera"
ARM_ONLY = "only applies to arm plants (a robot: a bundled name or a robot folder), not to free-camera"


def looks_like_path(text: str) -> bool:
    """The rule of this module: a robot folder is written as a path, a name never is."""
    return os.sep in text or "/" in text or text.startswith((".", "~"))


class PlantRef(str):
    """The value of `plant`: a str (it compares, prints and serialises as the scenario gives it, a folder as its
    absolute path) that knows where the arm's description is read, ``robot_toml`` (None: the free camera)."""

    robot_toml: Path | None

    def __new__(cls, text: str, robot_toml: Path | None = None) -> PlantRef:
        self = super().__new__(cls, text)
        self.robot_toml = robot_toml
        return self

    def __reduce__(self) -> tuple[Any, ...]:  # pickled for sweep and check workers: keep the folder
        return (PlantRef, (str(self), self.robot_toml))

    @property
    def is_arm(self) -> bool:
        return self.robot_toml is not None

    @property
    def value(self) -> str:
        return str(self)

    @property
    def robot(self) -> str:
        """The arm's robot.toml, as the robot loaders take it (ValueError on the free camera: no robot)."""
        if self.robot_toml is None:
            raise ValueError("the free camera has no robot description")
        return str(self.robot_toml)


@cache
def _bundled() -> tuple[str, ...]:
    return tuple(available_robots())


def to_plant(where: str, value: Any) -> PlantRef:
    """`plant` as a :class:`PlantRef`, or a ConfigError naming `where` and what it accepts."""
    if isinstance(value, PlantRef):
        return value
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{where} must be a string ('free-camera', a robot name or a robot folder), got {value!r}")
    if value == FREE_CAMERA:
        return PlantRef(FREE_CAMERA)
    if not looks_like_path(value):
        if value not in _bundled():
            raise ConfigError(
                f"{where} = {value!r} is not 'free-camera' nor a bundled robot ({', '.join(_bundled())}); a robot "
                f"folder of your own is written as a path, e.g. plant = './{value}'"
            )
        return PlantRef(value, models_dir() / value / ROBOT_FILE)
    folder = Path(value).expanduser().resolve()
    robot_toml = folder / ROBOT_FILE
    if not robot_toml.is_file():
        raise ConfigError(f"{where} = {value!r} is not a robot folder: {robot_toml} does not exist")
    return PlantRef(str(folder), robot_toml)
