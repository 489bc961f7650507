"""Running scenarios for the check: one scenario file to flat metrics, many of them in worker processes."""

from __future__ import annotations

import multiprocessing
import time
import traceback
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from vsredund.check.values import flatten_metrics, plain
from vsredund.config import load_scenario


@dataclass(frozen=True)
class RunResult:
    path: str
    metrics: dict[str, Any] | None
    wall_time_s: float  # build + run + metrics, not the process start-up
    error: str | None = None


def run_scenario_file(path: str) -> RunResult:
    """Load, build, run one scenario and compute its metrics. Module-level so that worker processes can run it."""
    from vsredund.build import build_loop
    from vsredund.metrics import compute_metrics

    t0 = time.perf_counter()
    try:
        traj = build_loop(load_scenario(Path(path))).run()
        metrics = flatten_metrics(plain(compute_metrics(traj)))
    except Exception as exc:  # a crash is a result to report, not a reason to stop the other scenarios
        tb = traceback.format_exc(limit=3)
        return RunResult(path, None, time.perf_counter() - t0, f"{type(exc).__name__}: {exc}\n{tb}")
    return RunResult(path, metrics, time.perf_counter() - t0)


def run_scenarios(
    paths: Sequence[str], jobs: int = 1, on_done: Callable[[RunResult], None] | None = None
) -> dict[str, RunResult]:
    """Run every path; `jobs` > 1 uses worker processes started with "spawn" (MuJoCo/OpenGL dislike fork)."""
    results: dict[str, RunResult] = {}

    def done(r: RunResult) -> None:
        results[r.path] = r
        if on_done is not None:
            on_done(r)

    if jobs <= 1 or len(paths) <= 1:
        for p in paths:
            done(run_scenario_file(p))
        return results
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(jobs, len(paths)), mp_context=ctx) as pool:
        futures = {pool.submit(run_scenario_file, p): p for p in paths}
        for fut in as_completed(futures):
            try:
                done(fut.result())
            except Exception as exc:  # the worker itself died (e.g. a segfault in a native library)
                done(RunResult(futures[fut], None, float("nan"), f"worker failed: {type(exc).__name__}: {exc}"))
    return results
