"""A progress line on a terminal for long runs: iteration, ‖e‖ and rate, rewritten in place on stderr.

Only when the stream is a terminal (nothing when piped or redirected, so logs and captured output stay
clean), and at most a few times a second: the clock is read once every ``every`` iterations only.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from typing import TextIO

import numpy as np
from numpy.typing import NDArray

from vsredund.plant import PlantInfo
from vsredund.servo import Iteration, TaskShape
from vsredund.trajectory import Trajectory

__all__ = ["ProgressLine"]


class ProgressLine:
    """A :class:`vsredund.servo.ServoObserver` printing ``iteration k/N  ||e|| = …  … it/s``."""

    def __init__(
        self, max_iterations: int, stream: TextIO | None = None, every: int = 64, period_s: float = 0.25
    ) -> None:
        self.stream = sys.stderr if stream is None else stream
        self.enabled = self.stream.isatty()
        self._max_iterations, self._every, self._period_s = max_iterations, every, period_s
        self._t0 = self._last = 0.0
        self._shown = False

    @classmethod
    def if_terminal(cls, max_iterations: int, stream: TextIO | None = None) -> list[ProgressLine]:
        """[a ProgressLine] when the stream (stderr by default) is a terminal, else []: no cost when piped."""
        line = cls(max_iterations, stream)
        return [line] if line.enabled else []

    def on_start(self, info: PlantInfo, columns: Sequence[str], task: TaskShape) -> None:
        self._t0 = self._last = time.perf_counter()

    def on_iteration(self, it: Iteration, row: NDArray[np.float64]) -> None:
        if not self.enabled or it.k % self._every:
            return
        now = time.perf_counter()
        if now - self._last < self._period_s:
            return
        self._last = now
        rate = (it.k + 1) / max(now - self._t0, 1e-9)
        self.stream.write(
            f"\riteration {it.k + 1}/{self._max_iterations}  ||e|| = {it.step.error_norm:.3g}  {rate:,.0f} it/s\x1b[K"
        )
        self.stream.flush()
        self._shown = True

    def on_finish(self, trajectory: Trajectory) -> None:
        if self._shown:  # clear the line: the run's summary follows on stdout
            self.stream.write("\r\x1b[K")
            self.stream.flush()
