"""Selecting targets and running them: serial and parallel runs agree, bundled files are recognised."""

from __future__ import annotations

from check_helpers import BASE, copy_scenario

from vsredund import check as chk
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
