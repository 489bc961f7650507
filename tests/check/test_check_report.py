"""check-report.json and JUnit check-report.xml: one test case per scenario, one failure per regressed
metric, counts that add up."""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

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


# --- the exact formats (written against surviving mutants of check/report.py; tests/MUTATION.md) -------------


def _regressed_report(tmp_path=None):
    moved = chk.compare_metric("iterations", {"value": 412, "abs": 2}, 342)
    # a value JSON cannot encode (here a path) is written as its text, not a crash. Kills: `default=str` dropped.
    odd = chk.MetricResult("where", "", "p", chk.NEW, "", None, Path("/runs/p"))
    s = _scenario("x", chk.FAIL, [moved, odd])
    s.updated, s.warnings = True, ["w"]
    return chk.CheckReport([s], "g", True, 1.5, 2)


def test_report_dict_has_the_documented_keys_at_every_level():
    # Kills: every key of check-report.json renamed (XX…XX, upper case); the schema is what CI tools read.
    metric = {
        "metric": "iterations",
        "verdict": chk.REGRESSED,
        "expected": {"value": 412, "abs": 2},
        "expected_text": "412 ± 2",
        "measured": 342,
        "detail": "moved -70, allowed ± 2",
    }
    new = {"metric": "where", "verdict": chk.NEW, "expected": None, "expected_text": "", "measured": Path("/runs/p")}
    assert chk.report_dict(_regressed_report()) == {
        "ok": False,
        "update": True,
        "golden_dir": "g",
        "jobs": 2,
        "wall_time_s": 1.5,
        "counts": {chk.PASS: 0, chk.FAIL: 1, chk.NO_EXPECTATION: 0, chk.ERROR: 0},
        "scenarios": [
            {
                "name": "x",
                "path": "x.toml",
                "plant": "free-camera",
                "kind": chk.DETERMINISTIC,
                "golden": "g/x.json",
                "status": chk.FAIL,
                "updated": True,
                "wall_time_s": 0.5,
                "error": None,
                "warnings": ["w"],
                "regressions": ["iterations"],
                "metrics": [metric, {**new, "detail": ""}],
            }
        ],
    }


def test_write_reports_creates_nested_folders_overwrites_and_indents_by_two(tmp_path):
    # Kills: mkdir without parents / without exist_ok (a second check into the same folder), indent None or 3.
    where = tmp_path / "a" / "b"
    report = _regressed_report()
    assert chk.write_reports(report, where) == [where / "check-report.json", where / "check-report.xml"]
    chk.write_reports(report, where)
    text = (where / "check-report.json").read_text(encoding="utf-8")
    assert text.startswith('{\n  "ok": false,\n  "update": true,') and text.endswith("}\n")
    assert read_report(where)["scenarios"][0]["metrics"][1]["measured"] == "/runs/p"
    ET.parse(where / "check-report.xml")


def test_junit_xml_names_the_suite_its_classes_and_times():
    # Kills: the suite's name, skipped or time attribute dropped or mutated, the classname dropped, a finite
    # wall time written as 0, the error type mutated, an error without a message given one.
    crashed = _scenario("a", chk.ERROR, error=None, wall_time_s=0.25)
    report = chk.CheckReport([crashed], "g", False, 1.5, 1)
    root = ET.fromstring(chk.junit_xml(report).split("\n", 1)[1])
    assert root.get("name") == "vsredund-check"
    suite = root.find("testsuite")
    assert suite is not None
    assert (suite.get("name"), suite.get("skipped"), suite.get("time")) == ("vsredund-check", "0", "1.500")
    case = suite.find("testcase")
    assert case is not None and (case.get("classname"), case.get("time")) == ("vsredund.check.free-camera", "0.250")
    error = case.find("error")
    assert error is not None and (error.get("type"), error.get("message")) == ("run-error", "")


def _cells(table):
    """The table's cells, row by row (the header first, the dashes left out), whatever the padding."""
    lines = table.splitlines()
    starts = [m.start() for m in re.finditer(r"-+", lines[1])]  # the dashes line marks each column
    spans = list(zip(starts, [*starts[1:], None], strict=True))
    return [[line[a:b].strip() for a, b in spans] for line in [lines[0], *lines[2:]]]


def test_summary_table_has_a_row_per_scenario_and_says_which_golden_was_updated():
    # Kills: the header renamed, " (golden updated)" mutated, always or never added, the status dropped.
    updated = _scenario("bb", chk.FAIL, wall_time_s=1.25)
    updated.updated = True
    report = chk.CheckReport([_scenario("a", chk.PASS), updated], "g", True, 2.0, 1)
    assert _cells(chk.summary_table(report)) == [
        ["scenario", "plant", "kind", "status", "wall time [s]"],
        ["a", "free-camera", chk.DETERMINISTIC, "pass", "0.50"],
        ["bb", "free-camera", chk.DETERMINISTIC, "regressed (golden updated)", "1.25"],
    ]


def _tree(el):
    """An XML element as (tag, attributes, text, children), blank text (indentation) as None."""
    text = el.text if el.text and el.text.strip() else None
    return (el.tag, dict(el.attrib), text, [_tree(c) for c in el])


def test_junit_xml_document_of_a_regression_a_missing_golden_file_and_a_crash():
    # The whole document, written by hand from the JUnit conventions the docstring states. Kills: any
    # element or attribute name or value mutated or dropped (testsuites' counts copied from the suite, the
    # failure types, the regression's JSON keys, system-out and its warnings one per line).
    moved = chk.compare_metric("iterations", {"value": 412, "abs": 2}, 342)
    failed = _scenario("x", chk.FAIL, [moved])
    failed.warnings = ["w1", "w2"]
    report = chk.CheckReport(
        [failed, _scenario("n", chk.NO_EXPECTATION), _scenario("e", chk.ERROR, error="Boom: x\ntb")], "g", False, 1.5, 1
    )
    counts = {"tests": "3", "failures": "2", "errors": "1"}
    case = {"classname": "vsredund.check.free-camera", "time": "0.500"}
    regression = '{"metric": "iterations", "expected": {"value": 412, "abs": 2}, "measured": 342}'
    message = "iterations: expected 412 ± 2, measured 342: moved -70, allowed ± 2"
    assert _tree(ET.fromstring(chk.junit_xml(report).split("\n", 1)[1])) == (
        "testsuites",
        {"name": "vsredund-check", **counts},
        None,
        [
            (
                "testsuite",
                {"name": "vsredund-check", **counts, "skipped": "0", "time": "1.500"},
                None,
                [
                    (
                        "testcase",
                        {**case, "name": "x"},
                        None,
                        [
                            ("failure", {"type": "regression", "message": message}, regression, []),
                            ("system-out", {}, "wall time 0.500 s; golden g/x.json\nw1\nw2", []),
                        ],
                    ),
                    (
                        "testcase",
                        {**case, "name": "n"},
                        None,
                        [
                            (
                                "failure",
                                {"type": "no-expectation", "message": "no golden file g/n.json"},
                                "run `vsredund check n.toml --golden g --update` and review the new file",
                                [],
                            ),
                            ("system-out", {}, "wall time 0.500 s; golden g/n.json", []),
                        ],
                    ),
                    (
                        "testcase",
                        {**case, "name": "e"},
                        None,
                        [
                            ("error", {"type": "run-error", "message": "Boom: x"}, "Boom: x\ntb", []),
                            ("system-out", {}, "wall time 0.500 s; golden g/e.json", []),
                        ],
                    ),
                ],
            )
        ],
    )


def test_metric_table_lists_every_metric_and_a_crashed_run_as_one_error_row():
    # Kills: the crash row written for the other scenarios, its cells or the header mutated.
    moved = chk.compare_metric("iterations", {"value": 412, "abs": 2}, 342)
    scenarios = [_scenario("x", chk.FAIL, [moved]), _scenario("e", chk.ERROR, error="boom")]
    assert _cells(chk.metric_table(scenarios)) == [
        ["scenario", "metric", "expected", "measured", "verdict"],
        ["x", "iterations", "412 ± 2", "342", chk.REGRESSED],
        ["e", "(run)", "", "", "ERROR"],
    ]


def test_status_line_lists_every_regression_and_new_metric_and_an_update():
    # Kills: the names joined with another separator, ", golden updated" mutated or replacing the rest.
    moved = [chk.compare_metric(m, {"value": 1}, 2) for m in ("a", "b")]
    new = [chk.MetricResult(m, "", "1", chk.NEW) for m in ("c", "d")]
    s = _scenario("x", chk.FAIL, [*moved, *new], wall_time_s=0.125)
    s.updated = True
    assert (
        chk.status_line(s) == "x: regressed (a, b), 2 metric(s) not in the golden file (c, d), golden updated in 0.12 s"
    )
