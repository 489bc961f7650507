"""Rotation matrices ↔ MuJoCo quaternions (w, x, y, z), for the spec builder, the simulator and the meshes."""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["quat_from_rotation", "rotation_from_quat"]


def quat_from_rotation(R: NDArray[np.float64]) -> NDArray[np.float64]:
    """MuJoCo quaternion (w, x, y, z) of a 3×3 rotation matrix."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=np.float64).ravel())
    return q


def rotation_from_quat(quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """3×3 rotation matrix of a MuJoCo quaternion (w, x, y, z)."""
    R = np.empty(9)
    mujoco.mju_quat2Mat(R, np.asarray(quat, dtype=np.float64))
    return R.reshape(3, 3)
