"""Run a sweep: plan every variant (all validated first), skip the runs already done in DIR, run the rest on
a backend with its progress on stderr, and write DIR/results.parquet.

The progress is a bar (tqdm) where stderr is a terminal; in a log file or a pipe, where a bar's carriage
returns would pile up, a plain line at most every ``LOG_PERIOD_S``."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, TextIO

from vsredund.provenance import versions
from vsredund.sweep.backends import Backend
from vsredund.sweep.engine import Runner
from vsredund.sweep.results import PartWriter, compact_parts, read_outcomes, write_results
from vsredund.sweep.spec import SweepSpec, plan_runs
from vsredund.sweep.worker import ERROR

__all__ = ["LOG_PERIOD_S", "run_sweep"]

LOG_PERIOD_S = 30.0  # a line in a log every half minute: a long sweep shows it is alive, a short one stays quiet


def run_sweep(
    spec: SweepSpec,
    out_dir: Path,
    backend: Backend,
    runner: Runner,
    *,
    engine: str = "numpy",
    progress: bool = True,
    log: TextIO | None = None,
) -> Path:
    """Run what is not done yet and return the path of results.parquet; messages and progress (unless
    `progress` is False) go to `log` (default: stderr)."""
    log = log or sys.stderr
    backend.start(runner)  # the workers start (import, load the kernel) while the plan is made
    try:
        return _run(spec, out_dir, backend, runner, engine, progress, log)
    finally:
        backend.close()


def _run(
    spec: SweepSpec, out_dir: Path, backend: Backend, runner: Runner, engine: str, progress: bool, log: TextIO
) -> Path:
    plan = plan_runs(spec)  # raises before anything runs if any variant is refused
    distinct = {run.run_id: run.scenario for run in plan}
    out_dir.mkdir(parents=True, exist_ok=True)
    done = read_outcomes(out_dir)
    todo = [(run_id, scenario) for run_id, scenario in distinct.items() if run_id not in done]
    print(
        f"vsredund sweep: {len(plan)} rows, {len(distinct)} distinct runs, "
        f"{len(distinct) - len(todo)} already done in {out_dir}, {len(todo)} to run",
        file=log,
    )
    failures = sum(done[run_id]["status"] == ERROR for run_id in distinct if run_id in done)
    recorded = dict(done)  # every outcome in DIR, as read_outcomes would give it once the parts are flushed
    writer = PartWriter(out_dir)
    shown = _Progress(log, progress, len(distinct), len(distinct) - len(todo), failures)
    try:
        for outcomes in backend.run(todo, runner):
            writer.add(outcomes)
            for outcome in outcomes:
                recorded.setdefault(outcome["run_id"], outcome)
            failures += sum(o["status"] == ERROR for o in outcomes)
            shown.update(len(outcomes), failures)
    finally:  # interrupted or not, what finished is on disk for the next attempt
        shown.close()
        writer.flush()
    compact_parts(out_dir, list(recorded.values()))
    meta = {
        "spec": str(spec.path),
        "spec_text": spec.path.read_text(encoding="utf-8") if spec.path.is_file() else "",
        "base": spec.base_ref,
        "seed": spec.seed,
        "runs": spec.runs,
        "engine": engine,
        "grid_columns": spec.grid_columns(),
        "random_columns": list(spec.random),
        "cells": spec.cell_labels(),
        "versions": versions(),  # of this process's installation (the runs carry no provenance each)
    }
    if failures:
        print(f"vsredund sweep: {failures} of {len(distinct)} runs raised (status 'error')", file=log)
    return write_results(out_dir, plan, recorded, meta)


class _Progress:
    """A tqdm bar where `log` is a terminal, else a plain line at most every LOG_PERIOD_S; nothing when not
    `enabled` (--no-progress)."""

    def __init__(self, log: TextIO, enabled: bool, total: int, done: int, failures: int) -> None:
        self.log, self.total, self.done, self.failures = log, total, done, failures
        self.lines = enabled and not log.isatty()
        self._start_done, self._t0 = done, time.monotonic()
        self._last = self._t0
        self.bar: Any = None
        if enabled and not self.lines:
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=done, file=log, unit="run")
            self.bar.set_postfix(failures=failures)

    def update(self, finished: int, failures: int) -> None:
        self.done += finished
        self.failures = failures
        if self.bar is not None:
            self.bar.update(finished)
            self.bar.set_postfix(failures=failures)
        elif self.lines and time.monotonic() - self._last >= LOG_PERIOD_S:
            self._last = now = time.monotonic()
            rate = (self.done - self._start_done) / max(now - self._t0, 1e-9)
            left = f", about {(self.total - self.done) / rate:.0f} s left" if rate > 0 else ""
            print(f"vsredund sweep: {self.done} of {self.total} runs done, {failures} raised{left}", file=self.log)
            self.log.flush()

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
