"""Secondary tasks: the vector g that the projector filters (eq 1, 8, 29, 31).

A secondary task sees one iteration's :class:`TaskContext` and returns g in *joint space* (for the
free-flying camera the "joints" are the six twist components). Tasks do not project: the controller
applies P to the sum of all tasks' g, so a task may use P (e.g. the iterative joint-limit scheme, which
chooses its gain so that the *projected* correction cancels the main task's motion towards a limit).
Several tasks are combined by summing their g before projection (:func:`combined_velocity`): P is
linear, so P·Σg = Σ P·g, and each task stays ignorant of the others.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from vsredund.control.context import Context, ImageMargins, Proximity
from vsredund.control.linalg import pinv
from vsredund.control.projectors import Projection
from vsredund.errors import PartError


class TaskContext(NamedTuple):
    """What one iteration offers a secondary task. Arrays are read-only views, never mutated. Made every
    iteration that has a secondary task: a NamedTuple, immutable and cheaper to build than a dataclass."""

    q: NDArray[np.float64]  # joint positions (rad); the pose vector is unused for the free camera
    J_cam: NDArray[np.float64] | None  # 6×n joint velocity -> camera twist (camera frame); None: free camera
    qdot_main: NDArray[np.float64]  # n, main-task joint velocity of this iteration
    projection: Projection  # the projector that will filter g, as a map g ↦ P·g
    proximity: Proximity | None = None  # robot–obstacle distances, where the plant has obstacles
    # the occluder's image margins to the features (px) and their rows (px/rad), where an occluder is in view;
    # (control/occlusion.py builds them)
    occlusion: ImageMargins | None = None
    # the whole iteration (poses T_cam_target / T_world_cam, the arm's kinematics for point and frame
    # Jacobians, k, dt) as the loop gave it to the controller; None when the controller was called without one
    context: Context | None = None

    @property
    def projector(self) -> NDArray[np.float64]:
        """P (n×n), formed at each read (a task reads it once): most tasks never need the matrix (the
        controller applies P·g from its factors)."""
        return self.projection.matrix()


class SecondaryTask(Protocol):
    """Anything that proposes a joint-space motion g for one iteration."""

    def joint_velocity(self, ctx: TaskContext) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class ConstantTwist:
    """The paper's secondary task: a constant camera twist (m/s, rad/s), mapped to joints by J_cam⁺."""

    twist_cam: NDArray[np.float64]  # (vx, vy, vz, wx, wy, wz) in the camera frame

    def joint_velocity(self, ctx: TaskContext) -> NDArray[np.float64]:
        if ctx.J_cam is None:  # free camera: the controlled velocity *is* the camera twist
            return self.twist_cam.copy()
        return pinv(ctx.J_cam) @ self.twist_cam


@dataclass(frozen=True)
class ConstantJointVelocity:
    """A constant joint-space g (rad/s), e.g. a preferred self-motion."""

    qdot: NDArray[np.float64]

    def joint_velocity(self, ctx: TaskContext) -> NDArray[np.float64]:
        return self.qdot.copy()


def combined_velocity(tasks: Sequence[SecondaryTask], ctx: TaskContext) -> NDArray[np.float64] | None:
    """Sum of every task's g (None when there is no secondary task at all). A task that raises, or returns
    anything but n joint velocities, is named in a :class:`vsredund.errors.PartError` (the loop stops on it)."""
    if not tasks:
        return None
    shape = ctx.qdot_main.shape
    g = None
    for task in tasks:
        try:
            g_task = task.joint_velocity(ctx)
        except Exception as exc:  # a user's task: the loop stops the run with its name (and prints its traceback)
            raise PartError(f"secondary task {type(task).__name__} raised {type(exc).__name__}: {exc}") from exc
        if getattr(g_task, "shape", None) != shape:
            raise PartError(
                f"secondary task {type(task).__name__} returned g of shape {getattr(g_task, 'shape', type(g_task))}, "
                f"expected {shape} (one velocity per joint)"
            )
        g = g_task if g is None else g + g_task
    return g
