"""A sweep killed with SIGKILL mid-run resumes: every run ends up recorded once, the done ones are not redone."""

from __future__ import annotations

import re

import pytest
from sweep_helpers import FAST_SPEC, kill_group, sweep_process, wait_for, write_spec

from vsredund.sweep.results import PARTS_DIR, read_outcomes, read_results
from vsredund.sweep.spec import load_spec, plan_runs


@pytest.mark.slow
def test_resume_after_sigkill(tmp_path):
    spec_path = write_spec(tmp_path, FAST_SPEC.format(runs=150))
    out = tmp_path / "out"
    total = len({r.run_id for r in plan_runs(load_spec(spec_path))})
    first = sweep_process(spec_path, "--out", out, "--workers", "1")
    try:
        wait_for(lambda: any((out / PARTS_DIR).glob("part-*.parquet")), 120, "the first part file")
    finally:
        kill_group(first)  # the sweep and its worker process, mid-run
    assert not (out / "results.parquet").exists()
    before = read_outcomes(out)
    assert 0 < len(before) < total

    second = sweep_process(spec_path, "--out", out, "--workers", "1")
    _, err = second.communicate(timeout=300)
    assert second.returncode == 0, err
    done, todo = map(int, re.search(r"(\d+) already done in .*, (\d+) to run", err).groups())
    assert (done, todo) == (len(before), total - len(before))  # only what was missing ran again

    rows, _ = read_results(out)
    assert len(rows) == total and len({r["run_id"] for r in rows}) == total  # none lost
    assert all(r["status"] != "error" for r in rows)
    after = read_outcomes(out)
    assert len(list((out / PARTS_DIR).glob("part-*.parquet"))) == 1  # compacted
    for run_id, outcome in before.items():  # the runs done before the kill kept their record and worker
        assert after[run_id] == outcome
    first_workers = {o["worker"] for o in before.values()}
    redone = [o for run_id, o in after.items() if run_id not in before and o["worker"] in first_workers]
    assert not redone
