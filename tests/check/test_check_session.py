"""One check's judgement of one run (`judge`) and the session around it (`check`), fed hand-made runs: every
field of the report is written here from the rules in vsredund.check.session's docstrings, not read back."""

from __future__ import annotations

import dataclasses
import json
import time

import pytest
from check_helpers import BASE

from vsredund import check as chk
from vsredund.check import session


@pytest.fixture
def target(tmp_path):
    """BASE (a free-camera, deterministic scenario) with a one-metric golden file that is not on disk."""
    (t,) = chk.select_targets([BASE])
    golden = {"scenario": BASE, "metrics": {"iterations": {"value": 3}}}
    return dataclasses.replace(t, golden_path=tmp_path / f"{BASE}.json", golden=golden)


def _report(target, status, results=(), **fields):
    """The report judge() must give, built from the target by hand."""
    base = dict(name=BASE, path="run.toml", plant="free-camera", kind="deterministic", wall_time_s=0.5)
    return chk.ScenarioReport(
        **base, golden_path=str(target.golden_path), status=status, results=list(results), **fields
    )


def test_a_crashed_run_is_an_error_with_the_targets_identity(target):
    # Kills: the report's path, plant, kind or status wired to None, the error not handed on.
    run = chk.RunResult("run.toml", None, 0.5, "RuntimeError: boom")
    assert chk.judge(target, run) == _report(target, chk.ERROR, error="RuntimeError: boom")


def test_a_run_within_its_golden_file_passes_and_the_file_is_left_alone(target):
    # Kills: `update` on by default (judge would write the golden file of every check).
    run = chk.RunResult("run.toml", {"iterations": 3}, 0.5)
    ok = chk.MetricResult("iterations", "3 exactly", "3", chk.OK, "", {"value": 3}, 3)
    assert chk.judge(target, run) == _report(target, chk.PASS, [ok])
    assert not target.golden_path.exists()


def test_a_moved_metric_regresses(target):
    run = chk.RunResult("run.toml", {"iterations": 4}, 0.5)
    moved = chk.MetricResult("iterations", "3 exactly", "4", chk.REGRESSED, "moved +1, allowed ± 0", {"value": 3}, 4)
    assert chk.judge(target, run) == _report(target, chk.FAIL, [moved])


def test_without_a_golden_file_every_metric_is_new_and_the_run_has_no_expectation(target):
    run = chk.RunResult("run.toml", {"iterations": 3}, 0.5)
    new = chk.MetricResult("iterations", "", "3", chk.NEW, "no golden file", None, 3)
    no_file = dataclasses.replace(target, golden=None)
    assert chk.judge(no_file, run) == _report(no_file, chk.NO_EXPECTATION, [new])


def test_update_rewrites_the_file_lists_what_moved_and_passes(target):
    run = chk.RunResult("run.toml", {"iterations": 4}, 0.5)
    rep = chk.judge(target, run, update=True)
    moved = chk.MetricResult("iterations", "3 exactly", "4", chk.REGRESSED, "moved +1, allowed ± 0", {"value": 3}, 4)
    assert rep == _report(target, chk.PASS, [moved], updated=True)
    written = json.loads(target.golden_path.read_text(encoding="utf-8"))
    assert written["metrics"]["iterations"] == {"value": 4}  # the hand-set "exactly" kept, the value moved
    assert chk.judge(target, run, update=True).updated is False  # the same run again: nothing to rewrite


def test_a_run_with_rendered_metrics_counts_as_rendered(target):
    # The policy's rule: a run producing detection_error_px is a rendered run, whatever the scenario file says.
    # Kills: the kind judged from the scenario alone (the run's metrics not handed to scenario_kind).
    run = chk.RunResult("run.toml", {"iterations": 3, "detection_error_px.max": 0.2}, 0.5)
    assert chk.judge(target, run).kind == chk.RENDERED


def test_update_writes_the_targets_plant_and_the_runs_kind(target):
    # Kills: the plant not handed to updated_golden (the file's "plant" would be null).
    chk.judge(target, chk.RunResult("run.toml", {"iterations": 3}, 0.5), update=True)
    written = json.loads(target.golden_path.read_text(encoding="utf-8"))
    assert (written["scenario"], written["plant"], written["kind"]) == (BASE, "free-camera", "deterministic")


def test_an_update_that_would_still_regress_fails_loudly(target, monkeypatch):
    # updated_golden cannot produce such a file; if it ever did, judge must not report "pass".
    # Kills: the re-check's verdict dropped (`FAIL if recheck else PASS` → always PASS).
    def broken_update(old, name, plant, kind, metrics, *, tolerance):
        return {"scenario": name, "metrics": {"iterations": {"value": 99}}}, []

    monkeypatch.setattr(session, "updated_golden", broken_update)
    rep = chk.judge(target, chk.RunResult("run.toml", {"iterations": 3}, 0.5), update=True)
    assert rep.status == chk.FAIL
    assert rep.warnings == [
        f"{BASE}: still regressed after --update: iterations: expected 99 exactly, measured 3: moved -96, allowed ± 0"
    ]


def test_check_reports_in_target_order_with_progress_and_its_settings(target, monkeypatch, tmp_path):
    # run_scenarios replaced by a stub that finishes the runs in reverse order: the report must still follow
    # the targets, on_done must count 1, 2 of 2, and the defaults are one job and no update.
    # Kills: the defaults `jobs = 1` → 2 and `update = False` → True, and the progress counts.
    other = dataclasses.replace(target, name="other", path=tmp_path / "other.toml")
    calls = []

    def stub_run(paths, jobs, on_done):
        calls.append((list(paths), jobs))
        for p in reversed(paths):
            on_done(chk.RunResult(p, {"iterations": 3}, 0.5))
        return {}

    monkeypatch.setattr(session, "run_scenarios", stub_run)
    progress = []
    report = chk.check(
        [target, other], golden=tmp_path, on_done=lambda r, done, total: progress.append((r.name, done, total))
    )
    assert calls == [([str(target.path), str(other.path)], 1)]
    assert progress == [("other", 1, 2), (BASE, 2, 2)]
    assert [s.name for s in report.scenarios] == [BASE, "other"]
    assert (report.golden_dir, report.update, report.jobs) == (str(tmp_path), False, 1)
    # a property, not a timing. Kills: `perf_counter() - t0` → `+ t0`.
    assert 0.0 <= report.wall_time_s < time.perf_counter()
    assert not target.golden_path.exists()
    # and the jobs asked for reach the runner and the report. Kills: `jobs` not handed to run_scenarios.
    assert chk.check([target], jobs=3, golden=tmp_path).jobs == 3 and calls[-1] == ([str(target.path)], 3)
