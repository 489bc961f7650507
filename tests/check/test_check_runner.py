"""Selecting targets and running them: serial and parallel runs agree, bundled files are recognised."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from concurrent.futures import Future
from concurrent.futures.process import BrokenProcessPool
from multiprocessing.context import BaseContext
from typing import ClassVar

import pytest
from check_helpers import BASE, copy_scenario

from vsredund import check as chk
from vsredund.check import runner
from vsredund.config import load_scenario, scenario_paths


def test_parallel_jobs_give_the_same_verdicts_and_values():
    targets = chk.select_targets([BASE, "paper-case1c"])
    serial = chk.check(targets, jobs=1)
    parallel = chk.check(targets, jobs=2)
    assert [s.status for s in serial.scenarios] == [s.status for s in parallel.scenarios] == [chk.PASS, chk.PASS]
    assert [[r.value for r in s.results] for s in serial.scenarios] == [
        [r.value for r in s.results] for s in parallel.scenarios
    ]


def test_targets_know_whether_they_are_a_bundled_file(tmp_path):
    copy = copy_scenario(tmp_path)
    by_name, by_path = chk.select_targets([BASE, str(scenario_paths()["paper-case1c"])])
    assert (by_name.bundled_as, by_path.bundled_as) == (BASE, "paper-case1c")
    (own,) = chk.select_targets([str(copy)])
    assert own.name == BASE and own.bundled_as is None  # same name, another file


def test_quick_keeps_free_camera_scenarios_and_those_marked_quick():
    paths = scenario_paths()
    free = {n for n, p in paths.items() if load_scenario(p).plant == "free-camera"}
    marked = {t.name for t in chk.select_targets([]) if t.golden and t.golden.get("quick")}
    assert free and marked
    assert {t.name for t in chk.select_targets([], quick=True)} == free | marked


def test_run_scenario_file_reports_flat_plain_metrics():
    result = chk.run_scenario_file(str(scenario_paths()[BASE]))
    assert result.error is None and result.metrics is not None
    assert type(result.metrics["iterations"]) is int and type(result.metrics["converged"]) is bool
    assert not any(isinstance(v, dict) for v in result.metrics.values())


# --- the pool's bookkeeping, in this process -------------------------------------------------------------------
# The parallel-jobs test above runs the real pool, whose workers import the unmutated src/, so mutmut cannot
# see the bookkeeping through it. Below, the executor runs each submitted call at once in this process and
# run_scenario_file is replaced by a stub: what is left is run_scenarios' own logic.


class InlineExecutor:
    """A ProcessPoolExecutor stand-in that runs each call when it is submitted and records how it was made."""

    made: ClassVar[list[InlineExecutor]] = []

    def __init__(self, max_workers: int, mp_context: BaseContext) -> None:
        self.max_workers, self.mp_context = max_workers, mp_context
        InlineExecutor.made.append(self)

    def __enter__(self) -> InlineExecutor:
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def submit(self, fn: Callable[[str], chk.RunResult], path: str) -> Future[chk.RunResult]:
        future: Future[chk.RunResult] = Future()
        try:
            future.set_result(fn(path))
        except Exception as exc:  # as a real pool does: the exception surfaces in future.result()
            future.set_exception(exc)
        return future


def _stub_run(path: str) -> chk.RunResult:
    if path.startswith("dies"):
        raise BrokenProcessPool("a worker terminated abruptly")
    return chk.RunResult(path, {"path": path}, 0.25)


@pytest.fixture
def inline_pool(monkeypatch):
    InlineExecutor.made = []
    monkeypatch.setattr(runner, "ProcessPoolExecutor", InlineExecutor)
    monkeypatch.setattr(runner, "run_scenario_file", _stub_run)
    return InlineExecutor.made


@pytest.mark.parametrize(
    ("jobs", "paths", "workers"), [(2, ["a", "b", "c"], 2), (8, ["a", "b", "c"], 3), (2, ["a", "b"], 2)]
)
def test_jobs_use_a_spawn_pool_of_at_most_one_worker_per_scenario(inline_pool, jobs, paths, workers):
    # Kills: max_workers = jobs or len(paths) alone (max instead of min), the "fork" or default context (MuJoCo's
    # OpenGL state does not survive a fork), `len(paths) <= 1` → `<= 2` (two scenarios run serially).
    seen: list[chk.RunResult] = []
    results = chk.run_scenarios(paths, jobs=jobs, on_done=seen.append)
    (pool,) = inline_pool  # one pool, made once
    assert pool.max_workers == workers
    assert pool.mp_context.get_start_method() == "spawn"
    assert results == {p: chk.RunResult(p, {"path": p}, 0.25) for p in paths}
    # every result handed to on_done once, as the very object stored
    assert sorted(r.path for r in seen) == paths and all(results[r.path] is r for r in seen)


@pytest.mark.parametrize(("jobs", "paths"), [(1, ["a", "b"]), (0, ["a", "b"]), (4, ["a"]), (4, [])])
def test_one_job_or_one_scenario_runs_in_this_process_in_order(inline_pool, jobs, paths):
    # Kills: `jobs <= 1` → `< 1` and `len(paths) <= 1` → `< 1` (a pool started for a single job or scenario),
    # `and` for `or`, and on_done not called in the serial path.
    seen: list[str] = []
    results = chk.run_scenarios(paths, jobs=jobs, on_done=lambda r: seen.append(r.path))
    assert inline_pool == []
    assert seen == paths and list(results) == paths
    assert all(results[p] == chk.RunResult(p, {"path": p}, 0.25) for p in paths)


def test_one_job_is_the_default(inline_pool):
    # Kills: the default `jobs = 1` → 2 (worker processes nobody asked for).
    assert list(chk.run_scenarios(["a", "b"])) == ["a", "b"] and inline_pool == []


def test_without_on_done_both_paths_still_return_every_result(inline_pool):
    assert list(chk.run_scenarios(["a", "b"], jobs=1)) == ["a", "b"]
    assert sorted(chk.run_scenarios(["a", "b"], jobs=2)) == ["a", "b"]


def test_a_dead_worker_is_an_error_result_of_its_own_scenario_and_the_others_still_run(inline_pool):
    # Kills: the result filed under another path, the time not NaN (no time was measured), the message without
    # the exception's type or text, and one dead worker stopping the other scenarios.
    seen: list[str] = []
    results = chk.run_scenarios(["a", "dies", "b"], jobs=2, on_done=lambda r: seen.append(r.path))
    assert sorted(seen) == ["a", "b", "dies"]
    dead = results["dies"]
    assert dead.path == "dies" and dead.metrics is None and math.isnan(dead.wall_time_s)
    assert dead.error == "worker failed: BrokenProcessPool: a worker terminated abruptly"
    assert results["a"].error is None and results["b"].metrics == {"path": "b"}


def test_a_scenario_that_fails_to_load_is_an_error_result_not_an_exception(tmp_path):
    # Kills: the error text without the exception's type or message, metrics not None, no traceback.
    missing = tmp_path / "nowhere.toml"
    result = chk.run_scenario_file(str(missing))
    assert result.path == str(missing) and result.metrics is None
    assert result.error is not None
    first, *rest = result.error.splitlines()
    assert first.startswith("ScenarioError: ") and str(missing) in first
    assert rest[0] == "Traceback (most recent call last):"
    assert 0.0 <= result.wall_time_s < math.inf


def test_a_crash_keeps_the_three_outermost_frames_of_its_traceback(monkeypatch):
    # The error goes into check-report.json and a JUnit message: the frames nearest run_scenario_file say where
    # it failed, the rest is noise. Kills: `limit=3` → None or 4.
    def deep(n: int) -> None:
        if n == 0:
            raise RuntimeError("bad scenario")
        deep(n - 1)

    monkeypatch.setattr(runner, "load_scenario", lambda path: deep(10))
    result = chk.run_scenario_file("s.toml")
    assert result.error is not None and result.error.startswith("RuntimeError: bad scenario\n")
    assert result.error.count('\n  File "') == 3


def test_the_wall_time_is_the_time_the_call_took(monkeypatch):
    # A property, not a timing: the measured time lies between 0 and the time around the call.
    # Kills: `perf_counter() - t0` → `+ t0` (a time since the machine started) in both returns.
    monkeypatch.setattr(runner, "load_scenario", lambda path: 1 / 0)
    before = time.perf_counter()
    crashed = chk.run_scenario_file("s.toml")
    monkeypatch.undo()
    ok = chk.run_scenario_file(str(scenario_paths()[BASE]))
    around = time.perf_counter() - before
    assert crashed.error is not None and ok.error is None
    assert 0.0 <= crashed.wall_time_s <= around and 0.0 <= ok.wall_time_s <= around


def test_by_default_every_bundled_scenario_is_a_target():
    # Kills: `quick = False` → True by default (the full check would quietly run the quick subset).
    assert {t.name for t in chk.select_targets([])} == set(scenario_paths())


def test_a_file_named_twice_is_checked_once_and_the_names_after_it_are_kept():
    # Kills: the duplicate skipped with `break` instead of `continue` (every name after it dropped).
    by_path = str(scenario_paths()[BASE])
    assert [t.name for t in chk.select_targets([BASE, by_path, "paper-case1c"])] == [BASE, "paper-case1c"]


def test_two_files_with_one_stem_are_refused(tmp_path):
    with pytest.raises(chk.GoldenError) as exc:
        chk.select_targets([BASE, str(copy_scenario(tmp_path))])
    assert str(exc.value).startswith(f"two scenario files are called {BASE!r} (")
    assert str(exc.value).endswith("); golden files are keyed by scenario name, so check them separately")


def test_a_golden_file_of_another_scenario_is_refused(tmp_path):
    # Kills: the golden file loaded without the scenario's name (its "scenario" key then never checked).
    (tmp_path / f"{BASE}.json").write_text('{"scenario": "paper-case1c", "metrics": {}}', encoding="utf-8")
    with pytest.raises(chk.GoldenError) as exc:
        chk.select_targets([BASE], golden=tmp_path)
    assert f"\"scenario\" is 'paper-case1c', expected '{BASE}'" in str(exc.value)
