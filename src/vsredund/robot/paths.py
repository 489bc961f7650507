"""Where the robot files live: example-robot-data's share dir (URDFs, meshes) and vsredund's bundled models/.

The URDFs are used in place from the installed example-robot-data package (never copied into the repo),
found through the package's installed-file metadata so that any venv or prefix works; vsredund's own
robot.toml and scene.xml files are package data (:mod:`vsredund.resources`).
"""

from __future__ import annotations

import importlib.metadata
from functools import cache
from pathlib import Path

from vsredund.errors import ModelError
from vsredund.resources import available_robots, default_scene, models_dir, robot_file

__all__ = [
    "URDF_PACKAGE_PREFIX",
    "available_robots",
    "default_scene",
    "example_robot_data_dir",
    "models_dir",
    "robot_file",
]

# example-robot-data ≥ 4 is a cmeel wheel: its data sits under <site-packages>/cmeel.prefix/share/.
_ERD_DISTRIBUTION = "example-robot-data"
_ERD_SHARE = Path("cmeel.prefix") / "share" / "example-robot-data"
# URDFs write mesh paths as package://example-robot-data/robots/…, relative to the share dir's parent.
URDF_PACKAGE_PREFIX = "package://example-robot-data/"


@cache
def example_robot_data_dir() -> Path:
    """The share dir holding ``robots/<robot>_description/{urdf,meshes}`` of example-robot-data."""
    try:
        dist = importlib.metadata.distribution(_ERD_DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError as exc:
        raise ModelError(
            f"the Python package {_ERD_DISTRIBUTION!r} is not installed; install it with "
            f"`pip install {_ERD_DISTRIBUTION}` (it provides the Panda and UR5 URDFs)"
        ) from exc
    share = Path(str(dist.locate_file(_ERD_SHARE)))
    if not (share / "robots").is_dir():
        raise ModelError(f"{_ERD_DISTRIBUTION} is installed but {share / 'robots'} does not exist")
    return share
