"""Run a sweep: plan every variant (all validated first), skip the runs already done in DIR, run the rest on
a backend with a progress bar on stderr, and write DIR/results.parquet."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TextIO

from vsredund.provenance import versions
from vsredund.sweep.backends import Backend
from vsredund.sweep.engine import Runner
from vsredund.sweep.results import PartWriter, compact_parts, read_outcomes, write_results
from vsredund.sweep.spec import SweepSpec, grid_columns, plan_runs
from vsredund.sweep.worker import ERROR

__all__ = ["run_sweep"]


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
    """Run what is not done yet and return the path of results.parquet; messages and progress go to `log`
    (default: stderr)."""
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
    from tqdm import tqdm

    with tqdm(
        total=len(distinct), initial=len(distinct) - len(todo), file=log, unit="run", disable=not progress
    ) as bar:
        bar.set_postfix(failures=failures)
        try:
            for outcomes in backend.run(todo, runner):
                writer.add(outcomes)
                for outcome in outcomes:
                    recorded.setdefault(outcome["run_id"], outcome)
                failures += sum(o["status"] == ERROR for o in outcomes)
                bar.update(len(outcomes))
                bar.set_postfix(failures=failures)
        finally:  # interrupted or not, what finished is on disk for the next attempt
            writer.flush()
    compact_parts(out_dir, list(recorded.values()))
    meta = {
        "spec": str(spec.path),
        "spec_text": spec.path.read_text(encoding="utf-8") if spec.path.is_file() else "",
        "base": spec.base_ref,
        "seed": spec.seed,
        "runs": spec.runs,
        "engine": engine,
        "grid_columns": grid_columns(spec, plan),
        "random_columns": list(spec.random),
        "versions": versions(),  # of this process's installation (the runs carry no provenance each)
    }
    if failures:
        print(f"vsredund sweep: {failures} of {len(distinct)} runs raised (status 'error')", file=log)
    return write_results(out_dir, plan, recorded, meta)
