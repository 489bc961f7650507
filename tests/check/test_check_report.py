"""check-report.json and JUnit check-report.xml: one test case per scenario, one failure per regressed
metric, counts that add up."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from check_helpers import BASE, copy_scenario, golden_copy, read_report

from vsredund import check as chk
from vsredund.cli import main


def test_junit_xml_has_one_testcase_per_scenario_and_one_failure_per_regressed_metric(tmp_path):
    gdir = golden_copy(tmp_path, BASE, "paper-case1c")
    changed = copy_scenario(tmp_path, ("gain = 0.5 ", "gain = 0.6 "))
    unknown = copy_scenario(tmp_path, ('name = "paper-case2b"', 'name = "tmp-new"'), stem="tmp-new")
    rep = tmp_path / "rep"
    assert main(["check", "paper-case1c", str(changed), str(unknown), "--golden", str(gdir), "--report", str(rep)]) == 1

    report = read_report(rep)
    by_name = {s["name"]: s for s in report["scenarios"]}
    assert [by_name[n]["status"] for n in ("paper-case1c", BASE, "tmp-new")] == [chk.PASS, chk.FAIL, chk.NO_EXPECTATION]
    assert report["counts"] == {chk.PASS: 1, chk.FAIL: 1, chk.NO_EXPECTATION: 1, chk.ERROR: 0}
    regressed = by_name[BASE]["regressions"]
    assert regressed == [m["metric"] for m in by_name[BASE]["metrics"] if m["verdict"] == chk.REGRESSED]
    assert "iterations" in regressed  # a higher gain converges in fewer iterations

    root = ET.parse(rep / "check-report.xml").getroot()
    (suite,) = root.iter("testsuite")
    assert suite.get("tests") == "3" and suite.get("failures") == "2" and suite.get("errors") == "0"
    cases = {c.get("name"): c for c in suite.iter("testcase")}
    assert set(cases) == {"paper-case1c", BASE, "tmp-new"}
    assert cases["paper-case1c"].find("failure") is None
    failures = cases[BASE].findall("failure")
    assert [f.get("message", "").split(":")[0] for f in failures] == regressed
    assert all("moved" in f.get("message", "") for f in failures)
    assert [f.get("type") for f in cases["tmp-new"].findall("failure")] == ["no-expectation"]
    assert sum(len(c.findall("failure")) for c in cases.values()) == len(regressed) + 1


def _scenario(name, status, results=(), error=None, wall_time_s=0.5):
    return chk.ScenarioReport(
        name,
        f"{name}.toml",
        "free-camera",
        chk.DETERMINISTIC,
        f"g/{name}.json",
        wall_time_s,
        status,
        list(results),
        error,
    )


def test_a_crash_is_a_junit_error_and_a_dead_worker_has_time_zero():
    crashed = _scenario("a", chk.ERROR, error="RuntimeError: boom\ntraceback", wall_time_s=math.nan)
    report = chk.CheckReport([crashed, _scenario("b", chk.PASS)], "g", False, 1.0, 1)
    root = ET.fromstring(chk.junit_xml(report).split("\n", 1)[1])
    suite = root.find("testsuite")
    assert suite is not None and suite.get("errors") == "1" and suite.get("failures") == "0"
    case = suite.find("testcase")
    assert case is not None and case.get("time") == "0"
    error = case.find("error")
    assert (
        error is not None
        and error.get("message") == "RuntimeError: boom"
        and error.text == "RuntimeError: boom\ntraceback"
    )
    assert not report.ok


def test_status_line_names_regressions_and_new_metrics():
    moved = chk.compare_metric("iterations", {"value": 412, "abs": 2}, 342)
    new = chk.MetricResult("extra", "", "1", chk.NEW)
    line = chk.status_line(_scenario("x", chk.FAIL, [moved, new], wall_time_s=0.125))
    assert line == "x: regressed (iterations), 1 metric(s) not in the golden file (extra) in 0.12 s"
    assert chk.status_line(_scenario("y", chk.NO_EXPECTATION, [new])) == "y: no expectation in 0.50 s"


def test_format_table_pads_columns():
    assert chk.format_table([["a", "bbb"], ["cc", "d"]], ["h1", "h2"]) == "h1  h2\n--  ---\na   bbb\ncc  d"
