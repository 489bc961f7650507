"""What a sweep worker does with a batch of runs: run each, and turn its outcome into one plain record.

A worker process lives for the whole sweep and runs many batches; a run that raises becomes a record with
status "error" and the message, never a crash of the worker. Arm runs keep their MuJoCo model and GL contexts
for the whole worker: :mod:`vsredund.sim.mujoco.pool` hands each run the worker's built arm of that scene, reset
to a fresh build's state."""

from __future__ import annotations

import json
import os
import socket
import time
from collections.abc import Sequence
from typing import Any

from vsredund.config import Scenario
from vsredund.sweep.engine import Runner

__all__ = ["ERROR", "Outcome", "failed", "run_batch"]

ERROR = "error"
Outcome = dict[str, Any]  # the columns of results.OUTCOME_SCHEMA


def run_batch(batch: Sequence[tuple[str, Scenario]], runner: Runner) -> list[Outcome]:
    worker = f"{socket.gethostname()}:{os.getpid()}"
    outcomes = []
    for run_id, scenario in batch:
        t0 = time.perf_counter()
        try:
            result = runner(scenario)
            metrics = json.dumps(result.metrics, allow_nan=False)
        except Exception as exc:  # recorded, so that one bad run never stops the sweep
            outcome = _record(run_id, ERROR, None, None, f"{type(exc).__name__}: {exc}")
        else:
            outcome = _record(run_id, result.status.value, result.stop_reason, metrics, None)
        outcome["wall_time_s"] = time.perf_counter() - t0
        outcome["worker"] = worker
        outcomes.append(outcome)
    return outcomes


def failed(run_id: str, message: str) -> Outcome:
    """The record of a run whose worker could not give one (it died too often)."""
    record = _record(run_id, ERROR, None, None, message)
    record.update(wall_time_s=None, worker=None)
    return record


def _record(run_id: str, status: str, stop_reason: str | None, metrics: str | None, error: str | None) -> Outcome:
    return {"run_id": run_id, "status": status, "stop_reason": stop_reason, "metrics_json": metrics, "error": error}
