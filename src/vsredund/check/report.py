"""What a check produced, for machines (check-report.json, JUnit check-report.xml) and people (text tables)."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from vsredund.check.compare import NEW
from vsredund.check.session import ERROR, FAIL, NO_EXPECTATION, CheckReport, ScenarioReport


def report_dict(report: CheckReport) -> dict[str, Any]:
    """check-report.json: every scenario with its status, wall time and every metric's verdict."""
    return {
        "ok": report.ok,
        "update": report.update,
        "golden_dir": report.golden_dir,
        "jobs": report.jobs,
        "wall_time_s": report.wall_time_s,
        "counts": report.counts(),
        "scenarios": [
            {
                "name": s.name,
                "path": s.path,
                "plant": s.plant,
                "kind": s.kind,
                "golden": s.golden_path,
                "status": s.status,
                "updated": s.updated,
                "wall_time_s": s.wall_time_s,
                "error": s.error,
                "warnings": s.warnings,
                "regressions": [r.metric for r in s.regressions],
                "metrics": [
                    {
                        "metric": r.metric,
                        "verdict": r.verdict,
                        "expected": r.spec,
                        "expected_text": r.expected,
                        "measured": r.value,
                        "detail": r.detail,
                    }
                    for r in s.results
                ],
            }
            for s in report.scenarios
        ],
    }


def junit_xml(report: CheckReport) -> str:
    """check-report.xml: one <testcase> per scenario, one <failure> per regressed metric (or one for a
    missing golden file), an <error> for a run that crashed. The suite's ``failures`` attribute counts failed
    test cases (the JUnit convention), not <failure> elements."""
    counts = report.counts()
    suite = ET.Element(
        "testsuite",
        name="vsredund-check",
        tests=str(len(report.scenarios)),
        failures=str(counts[FAIL] + counts[NO_EXPECTATION]),
        errors=str(counts[ERROR]),
        skipped="0",
        time=f"{report.wall_time_s:.3f}",
    )
    for s in report.scenarios:
        case = ET.SubElement(
            suite,
            "testcase",
            classname=f"vsredund.check.{s.plant}",
            name=s.name,
            time=f"{s.wall_time_s:.3f}" if math.isfinite(s.wall_time_s) else "0",
        )
        if s.status == ERROR:
            el = ET.SubElement(
                case, "error", type="run-error", message=(s.error or "").splitlines()[0] if s.error else ""
            )
            el.text = s.error
        elif s.status == NO_EXPECTATION:
            el = ET.SubElement(case, "failure", type="no-expectation", message=f"no golden file {s.golden_path}")
            el.text = f"run `vsredund check {s.path} --golden {report.golden_dir} --update` and review the new file"
        else:
            for r in s.regressions:
                el = ET.SubElement(case, "failure", type="regression", message=r.message())
                el.text = json.dumps({"metric": r.metric, "expected": r.spec, "measured": r.value}, default=str)
        out = ET.SubElement(case, "system-out")
        out.text = f"wall time {s.wall_time_s:.3f} s; golden {s.golden_path}" + "".join(f"\n{w}" for w in s.warnings)
    root = ET.Element("testsuites", name="vsredund-check", tests=suite.get("tests", "0"))
    root.set("failures", suite.get("failures", "0"))
    root.set("errors", suite.get("errors", "0"))
    root.append(suite)
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_reports(report: CheckReport, directory: Path) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    json_path, xml_path = directory / "check-report.json", directory / "check-report.xml"
    json_path.write_text(json.dumps(report_dict(report), indent=2, default=str) + "\n", encoding="utf-8")
    xml_path.write_text(junit_xml(report), encoding="utf-8")
    return [json_path, xml_path]


def format_table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()  # noqa: E731
    return "\n".join([line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def metric_table(scenarios: Sequence[ScenarioReport]) -> str:
    """scenario, metric, expected, measured, verdict: every compared metric of every scenario given."""
    rows = []
    for s in scenarios:
        if s.status == ERROR:
            rows.append([s.name, "(run)", "", "", "ERROR"])
        for r in s.results:
            rows.append([s.name, r.metric, r.expected, r.measured, r.verdict])
    return format_table(rows, ["scenario", "metric", "expected", "measured", "verdict"])


def summary_table(report: CheckReport) -> str:
    """scenario, plant, kind, status, wall time."""
    rows = []
    for s in report.scenarios:
        status = s.status + (" (golden updated)" if s.updated else "")
        rows.append([s.name, s.plant, s.kind, status, f"{s.wall_time_s:.2f}"])
    return format_table(rows, ["scenario", "plant", "kind", "status", "wall time [s]"])


def status_line(s: ScenarioReport) -> str:
    """One line per scenario: "paper-case2b: pass in 0.05 s", the regressed metrics named, new metrics counted."""
    what = s.status
    if s.status == FAIL:
        what += " (" + ", ".join(r.metric for r in s.regressions) + ")"
    new = [r.metric for r in s.results if r.verdict == NEW]
    if new and s.status != NO_EXPECTATION:  # without a golden file every metric is new: nothing to add
        what += f", {len(new)} metric(s) not in the golden file ({', '.join(new)})"
    if s.updated:
        what += ", golden updated"
    return f"{s.name}: {what} in {s.wall_time_s:.2f} s"
