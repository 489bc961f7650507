"""Timing helpers of the benchmarks: best of several rounds, in wall or CPU time."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from vsredund.config import Scenario


def best_of(
    fn: Callable[[], object], number: int, rounds: int = 5, clock: Callable[[], float] = time.perf_counter
) -> float:
    """Seconds per call, best of `rounds` rounds of `number` calls, on `clock` (wall time by default)."""
    best = np.inf
    for _ in range(rounds):
        t0 = clock()
        for _ in range(number):
            fn()
        best = min(best, (clock() - t0) / number)
    return float(best)


# The engines are compared on the CPU time of this process (one core: BLAS and numba hold one thread), best of
# single runs: on a shared machine a 20 ms run is always preempted, so its wall time measures the neighbours;
# the ViSP driver reports its CPU time (std::clock) the same way.
cpu_time = time.process_time


def build_and_run(scenario: Scenario) -> object:
    """Build the loop and run it: what one run of a scenario costs in process."""
    from vsredund.build import build_loop

    return build_loop(scenario).run()
