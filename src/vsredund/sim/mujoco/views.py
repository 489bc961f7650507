"""The `vsredund render` views of an arm: its wrist image and an outside view, written as PNGs.

Apart from render.py because it drives a whole :class:`MujocoArm` (which itself renders through render.py's
ArmRenderer): one module above both, so that neither imports the other.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray

from vsredund.sim.mujoco.simulator import MujocoArm

__all__ = ["render_views"]


def render_views(
    robot_name: str,
    q: NDArray[np.float64] | None,
    T_world_target: NDArray[np.float64] | None,
    target_side_m: float | None,
    fovy_deg: float,
    width: int,
    height: int,
    out_dir: str | Path,
    *,
    pretty: bool = False,
) -> list[Path]:
    """Write the wrist image and an outside view of ``robot_name`` at q as PNGs; return their paths.

    ``None`` for q, the target pose or its side means the robot.toml defaults (home, default board).
    Files: ``<out_dir>/<robot>_wrist.png`` and ``<out_dir>/<robot>_outside.png`` (same width×height).
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with MujocoArm(robot_name, pretty=pretty) as arm:
        desc = arm.description
        arm.set_target(
            desc.T_world_target if T_world_target is None else np.asarray(T_world_target, dtype=np.float64),
            desc.target_side_m if target_side_m is None else target_side_m,
        )
        arm.set_q(desc.q_home if q is None else q)
        images = {
            "wrist": arm.render_wrist(fovy_deg, width, height),
            "outside": arm.render_outside(width, height),
        }
    paths = []
    for view, image in images.items():
        path = out / f"{desc.name}_{view}.png"
        if not cv2.imwrite(str(path), cv2.cvtColor(image, cv2.COLOR_RGB2BGR)):
            raise OSError(f"cannot write {path}")
        paths.append(path)
    return paths
