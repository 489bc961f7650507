"""Wrist images kept during a run for a figure: the frame where an occluder first comes into view, the one
where its image is closest to a feature, and the last frame (each with its iteration and margin). An observer
of the servo loop (:class:`vsredund.servo.ServoObserver`); three images at most are held, whatever the run's
length."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from vsredund.control.occlusion import min_margin
from vsredund.plant import PlantInfo
from vsredund.servo import Iteration, TaskShape
from vsredund.trajectory import Trajectory

__all__ = ["Snapshot", "WristSnapshots"]

Snapshot = tuple[str, int, NDArray[np.uint8]]  # (what, iteration, RGB image)


class WristSnapshots:
    def __init__(self) -> None:
        self._entry: Snapshot | None = None
        self._closest: tuple[float, Snapshot] | None = None
        self._last: Snapshot | None = None

    def on_start(self, info: PlantInfo, columns: Sequence[str], task: TaskShape) -> None:
        pass

    def on_iteration(self, it: Iteration, row: NDArray[np.float64]) -> None:
        image = it.measurement.image
        if image is None:
            return
        self._last = ("last", it.k, image)
        margin = min_margin(it.measurement.occlusion)
        if margin is None:
            return
        if self._entry is None:
            self._entry = (f"occluder enters ({margin:.0f} px)", it.k, image)
        if self._closest is None or margin < self._closest[0]:
            self._closest = (margin, (f"closest ({margin:.1f} px)", it.k, image))

    def on_finish(self, trajectory: Trajectory) -> None:
        pass

    def images(self) -> list[Snapshot]:
        """The kept frames in the order of the run (the last one is the run's final measurement)."""
        kept = [self._entry, None if self._closest is None else self._closest[1], self._last]
        return [s for s in kept if s is not None]
