"""Where an arm plant's features come from: the contract between a plant and its camera model.

A feature source turns the robot state into point features (the analytic projection of the true pose, or
a rendered image and detected corners). It lives in the vision layer so that sources never import the
plants that use them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class Features:
    s: NDArray[np.float64]  # normalised image coordinates (2N)
    Z: NDArray[np.float64]  # depths for the interaction matrix (N, m)
    image: NDArray[np.uint8] | None = None
    corners_px: NDArray[np.float64] | None = None


class FeatureSource(Protocol):
    def features(self, q: NDArray[np.float64], T_cam_target: NDArray[np.float64]) -> Features:
        """The features at joint positions q with the true target pose T_cam_target; ServoStop if lost."""
        ...

    def report(self) -> Mapping[str, float]:
        """The source's own metrics at the end of a run (e.g. the detection error against the truth)."""
        ...
