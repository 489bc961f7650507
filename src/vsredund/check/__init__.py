"""Regression check of convergence metrics: run scenarios, compare with reviewed expectations (golden files).

Logic only (no printing); ``vsredund check`` (:mod:`vsredund.commands.check`) is the CLI on top. One concept
per module:

- :mod:`~vsredund.check.golden`: the golden file schema, where the files live, loading and writing them;
- :mod:`~vsredund.check.compare`: the comparison rules (strict: lists element by element, tolerances combined
  as a maximum, a metric missing from the run is a regression);
- :mod:`~vsredund.check.policy`: the kind of run and the default tolerances ``--update`` writes;
- :mod:`~vsredund.check.update`: a golden file rewritten from measured values;
- :mod:`~vsredund.check.targets`: which scenarios, paired with which golden files;
- :mod:`~vsredund.check.runner`: running scenarios, in worker processes when asked;
- :mod:`~vsredund.check.session`: one check (run, judge, update) and its report;
- :mod:`~vsredund.check.report`: check-report.json, JUnit XML and text tables;
- :mod:`~vsredund.check.values`: metric values as plain, flat, printable data.

``tests/golden/README.md`` is the user's guide to the files and the reasons behind each tolerance.
"""

from vsredund.check.compare import IGNORED, NEW, OK, REGRESSED, MetricResult, compare, compare_metric, expected_text
from vsredund.check.golden import (
    DETERMINISTIC,
    RENDERED,
    GoldenError,
    format_golden,
    golden_dir,
    load_golden,
    write_golden,
)
from vsredund.check.policy import default_spec, scenario_kind
from vsredund.check.report import (
    format_table,
    junit_xml,
    metric_table,
    report_dict,
    status_line,
    summary_table,
    write_reports,
)
from vsredund.check.runner import RunResult, run_scenario_file, run_scenarios
from vsredund.check.session import ERROR, FAIL, NO_EXPECTATION, PASS, CheckReport, ScenarioReport, check, judge
from vsredund.check.targets import Target, select_targets
from vsredund.check.update import updated_golden
from vsredund.check.values import flatten_metrics

__all__ = [
    "DETERMINISTIC",
    "ERROR",
    "FAIL",
    "IGNORED",
    "NEW",
    "NO_EXPECTATION",
    "OK",
    "PASS",
    "REGRESSED",
    "RENDERED",
    "CheckReport",
    "GoldenError",
    "MetricResult",
    "RunResult",
    "ScenarioReport",
    "Target",
    "check",
    "compare",
    "compare_metric",
    "default_spec",
    "expected_text",
    "flatten_metrics",
    "format_golden",
    "format_table",
    "golden_dir",
    "judge",
    "junit_xml",
    "load_golden",
    "metric_table",
    "report_dict",
    "run_scenario_file",
    "run_scenarios",
    "scenario_kind",
    "select_targets",
    "status_line",
    "summary_table",
    "updated_golden",
    "write_golden",
    "write_reports",
]
