"""Comparing measured metrics with a golden file: the rules, strict by design.

Every condition a spec states must hold:

``{"equals": X}``
    the measured value is X. A bool equals only a bool (``true`` is not the count 1); NaN equals NaN; a list
    equals a list of the same length whose elements are equal one by one, in order, by these same rules
    (``["a", "b"]`` is not ``["a", "c"]`` nor ``["b", "a"]``).
``{"value": v, "abs": a, "rel": r}``
    ``|measured − v| ≤ max(a, r·|v|)``: the two tolerances combine as a maximum (the looser one wins), they
    are not added; ``rel`` is relative to the golden value ``v``, not to the measured one; a missing
    ``abs``/``rel`` counts as 0, so ``{"value": v}`` alone means exactly v. NaN matches only NaN.
``{"min": lo}``, ``{"max": hi}``
    ``lo ≤ measured``, ``measured ≤ hi`` (bounds included), alone or together with ``value``.
``{"ignore": true}``
    not compared (shown as "ignored").

A measured value that is not a number (a bool, a string, a list, null) fails every numeric spec.

A metric the golden file lists but the run does not produce is a **regression** ("missing from the run"):
a renamed or removed metric must not pass silently; ``--update`` drops it from the file, which then shows in
the diff. A metric the run produces but the golden file does not list is **new**: reported, not compared,
not a failure (``--update`` adds it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from vsredund.check.values import fmt, is_number

OK, REGRESSED, IGNORED, NEW = "ok", "REGRESSED", "ignored", "new"
MISSING_DETAIL = "missing from the run (renamed or removed? `--update` drops it from the golden file)"


@dataclass(frozen=True)
class MetricResult:
    metric: str
    expected: str  # human-readable spec ("" for new metrics)
    measured: str  # human-readable measured value ("" when absent)
    verdict: str  # ok, REGRESSED, ignored, new
    detail: str = ""  # what moved and by how much (regressions)
    spec: dict[str, Any] | None = None
    value: Any = None  # the measured value itself

    @property
    def regressed(self) -> bool:
        return self.verdict == REGRESSED

    def message(self) -> str:
        return f"{self.metric}: expected {self.expected}, measured {self.measured}: {self.detail}"


def expected_text(spec: dict[str, Any]) -> str:
    """A spec for humans: "412 ± 2", "0.47 ± 0.1%", "≤ 0.0001", "= true"."""
    if spec.get("ignore"):
        return "(ignored)"
    if "equals" in spec:
        return f"= {fmt(spec['equals'])}"
    parts = []
    if "value" in spec:
        tol = []
        if spec.get("abs"):
            tol.append(f"± {fmt(spec['abs'])}")
        if spec.get("rel"):
            tol.append(f"± {fmt(spec['rel'] * 100)}%")
        parts.append(" ".join([fmt(spec["value"]), " or ".join(tol) if tol else "exactly"]))
    if "min" in spec:
        parts.append(f"≥ {fmt(spec['min'])}")
    if "max" in spec:
        parts.append(f"≤ {fmt(spec['max'])}")
    return ", ".join(parts)


def equal(a: Any, b: Any) -> bool:
    """The ``equals`` rule of the module docstring."""
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def _inequality(expected: Any, measured: Any) -> str:
    """What differs, for the message: which element of a list, or the two values."""
    text = f"was {fmt(expected)}, now {fmt(measured)}"
    if isinstance(expected, list) and isinstance(measured, list):
        if len(expected) != len(measured):
            return f"{text} ({len(expected)} element(s) expected, {len(measured)} measured)"
        i = next(i for i, (x, y) in enumerate(zip(expected, measured, strict=True)) if not equal(x, y))
        return f"{text} (element {i} was {fmt(expected[i])}, now {fmt(measured[i])})"
    return text


def allowed_deviation(spec: dict[str, Any]) -> float:
    """max(abs, rel·|value|): the larger tolerance wins; they are not summed."""
    return max(float(spec.get("abs", 0.0)), float(spec.get("rel", 0.0)) * abs(float(spec["value"])))


def compare_metric(metric: str, spec: dict[str, Any], measured: Any, present: bool = True) -> MetricResult:
    """One metric against its spec (`present` False: the run did not produce it, a regression)."""
    exp = expected_text(spec)
    if not present:
        return MetricResult(metric, exp, "", REGRESSED, MISSING_DETAIL, spec)
    got = fmt(measured)
    if spec.get("ignore"):
        return MetricResult(metric, exp, got, IGNORED, "", spec, measured)
    if "equals" in spec:
        if equal(measured, spec["equals"]):
            return MetricResult(metric, exp, got, OK, "", spec, measured)
        return MetricResult(metric, exp, got, REGRESSED, _inequality(spec["equals"], measured), spec, measured)
    if not is_number(measured):
        return MetricResult(metric, exp, got, REGRESSED, f"expected a number, got {got}", spec, measured)
    x = float(measured)
    problems = []
    if "value" in spec:
        v = float(spec["value"])
        allowed = allowed_deviation(spec)
        if math.isnan(v) or math.isnan(x):
            if not (math.isnan(v) and math.isnan(x)):
                problems.append(f"was {fmt(v)}, now {got}")
        elif abs(x - v) > allowed:
            problems.append(f"moved {x - v:+.3g}, allowed ± {allowed:.3g}")
    if "min" in spec and not x >= spec["min"]:
        problems.append(f"below min {fmt(spec['min'])} by {spec['min'] - x:.3g}")
    if "max" in spec and not x <= spec["max"]:
        problems.append(f"above max {fmt(spec['max'])} by {x - spec['max']:.3g}")
    if problems:
        return MetricResult(metric, exp, got, REGRESSED, "; ".join(problems), spec, measured)
    return MetricResult(metric, exp, got, OK, "", spec, measured)


def new_metrics(metrics: dict[str, Any], detail: str, listed: dict[str, Any] | None = None) -> list[MetricResult]:
    """The measured metrics `listed` does not have, as "new" results (shown, never a failure)."""
    return [MetricResult(m, "", fmt(v), NEW, detail, None, v) for m, v in metrics.items() if m not in (listed or {})]


def compare(golden: dict[str, Any], metrics: dict[str, Any]) -> list[MetricResult]:
    """Every metric of the golden file (in its order), then the measured ones it does not list (as "new")."""
    specs: dict[str, dict[str, Any]] = golden["metrics"]
    out = [compare_metric(m, spec, metrics.get(m), m in metrics) for m, spec in specs.items()]
    return out + new_metrics(metrics, "not in the golden file", specs)
