"""The main visual task behind a contract, as the secondary tasks are (mink's ``compute_error`` /
``compute_jacobian``): the loop stacks whatever feature task it is given, so a second feature type is a new
class, not a change to the loop.

A feature task turns one iteration's :class:`vsredund.control.Context` (its ``measurement``, a
:class:`vsredund.plant.Measurement`) into the error e = s − s* and the interaction matrix L_s (k×6, camera
frame) that maps the camera twist to ṡ; the loop forms J_e = L_s · J_cam on arms.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np
from numpy.typing import NDArray

from vsredund.vision.features import DepthMode, feature_jacobian, interaction_matrix

if TYPE_CHECKING:
    from vsredund.control.context import Context
    from vsredund.plant import Measurement

__all__ = ["FeatureTask", "PointFeatureTask", "point_names"]


def point_names(n_points: int) -> tuple[str, ...]:
    """``x1, y1, x2, y2, …``: the names of n image points' coordinates, counted from 1 like the columns."""
    return tuple(f"{axis}{i}" for i in range(1, n_points + 1) for axis in "xy")


class FeatureTask(Protocol):
    """A main task declares its shape: k features, their names (the trajectory's s_i / e_i columns in that
    order, the plots' and Rerun's labels) and whether they are image points (x1, y1, x2, y2, …: only then
    drawn as points in the image); the loop checks every iteration's s, e and L against it."""

    names: tuple[str, ...]  # one per feature (k)
    image_points: bool
    s_star: NDArray[np.float64]  # the desired features (k), for recorders

    def compute_features(self, ctx: Context) -> NDArray[np.float64]:
        """s (k) of this iteration, as recorded."""
        ...

    def compute_error(self, ctx: Context) -> NDArray[np.float64]:
        """e (k) of this iteration (``ctx.measurement``: what the plant measured)."""
        ...

    def compute_jacobian(self, ctx: Context) -> NDArray[np.float64]:
        """L (k×6): ė = L v for the camera twist v (camera frame)."""
        ...


class PointFeatureTask:
    """Image points x = X/Z, y = Y/Z; e = s − s*; L_s per ViSP's CURRENT / DESIRED / MEAN choice."""

    image_points = True

    def __init__(self, s_star: NDArray[np.float64], Z_star: NDArray[np.float64], depth_mode: DepthMode) -> None:
        self.s_star = s_star
        self.names = point_names(s_star.shape[0] // 2)
        self.Z_star = Z_star
        self.depth_mode = DepthMode(depth_mode)  # also accepts the strings "current", "desired", "mean"
        self._L_star = interaction_matrix(s_star, Z_star)  # L_s(s*, Z*), constant: computed once

    def compute_features(self, ctx: Context) -> NDArray[np.float64]:
        m: Measurement = ctx.measurement  # type: ignore[assignment]  # the loop's context holds the plant's
        return m.s

    def compute_error(self, ctx: Context) -> NDArray[np.float64]:
        m: Measurement = ctx.measurement  # type: ignore[assignment]
        return m.s - self.s_star

    def compute_jacobian(self, ctx: Context) -> NDArray[np.float64]:
        m: Measurement = ctx.measurement  # type: ignore[assignment]
        return feature_jacobian(self.depth_mode, m.s, m.Z, self._L_star)
