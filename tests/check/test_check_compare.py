"""The comparison rules of vsredund.check.compare, one test per rule, each derived from the rule's text.

The strictness tests name, in a comment, the lenient variant of the code they fail on (the mutation they
kill): a list compared by length only, tolerances summed instead of combined as a maximum, a metric missing
from the run reported as "skipped"."""

from __future__ import annotations

import pytest

from vsredund import check as chk


@pytest.mark.parametrize(
    ("spec", "measured", "verdict"),
    [
        ({"equals": True}, True, chk.OK),
        ({"equals": True}, 1, chk.REGRESSED),  # a bool is not a number here
        ({"equals": 3}, True, chk.REGRESSED),
        ({"equals": None}, None, chk.OK),
        ({"equals": "converged"}, "diverged", chk.REGRESSED),
        ({"equals": float("nan")}, float("nan"), chk.OK),
        ({"value": 412, "abs": 2}, 414, chk.OK),  # bounds are inclusive
        ({"value": 412, "abs": 2}, 410, chk.OK),
        ({"value": 412, "abs": 2}, 415, chk.REGRESSED),
        ({"value": 412, "abs": 2}, 409, chk.REGRESSED),
        ({"value": 412}, 412, chk.OK),  # no tolerance given: exactly
        ({"value": 412}, 413, chk.REGRESSED),
        ({"value": 100.0, "rel": 0.01}, 100.9, chk.OK),
        ({"value": 100.0, "rel": 0.01}, 101.5, chk.REGRESSED),
        ({"max": 1e-4}, 9.9e-5, chk.OK),
        ({"max": 1e-4}, 1.1e-4, chk.REGRESSED),
        ({"min": 0.05}, 0.05, chk.OK),
        ({"min": 0.05}, 0.04, chk.REGRESSED),
        ({"value": 0.3, "abs": 0.1, "min": 0.25}, 0.22, chk.REGRESSED),  # inside value ± abs, below min
        ({"value": 1.0, "abs": 0.1}, float("nan"), chk.REGRESSED),
        ({"value": 1.0, "abs": 0.1}, "fast", chk.REGRESSED),
        ({"value": 1.0, "abs": 0.1}, [1.0], chk.REGRESSED),
        ({"min": 0.0}, None, chk.REGRESSED),
        ({"ignore": True}, 123, chk.IGNORED),
    ],
)
def test_compare_metric(spec, measured, verdict):
    assert chk.compare_metric("m", spec, measured).verdict == verdict


# --- rule: a list compares element by element ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("golden", "measured"),
    [
        (["stopped: joint limit"], ["stopped: velocity limit"]),  # same length, other event
        (["a", "b"], ["b", "a"]),  # same elements, other order
        ([[1, 2]], [[1, 3]]),  # nested lists, element by element all the way down
        ([True], [1]),  # elements follow the same rules: a bool is not the count 1
    ],
    ids=["other-event", "order", "nested", "bool-element"],
)
def test_a_list_with_the_same_length_but_other_elements_regresses(golden, measured):
    # Kills: lists compared by length only (`len(a) == len(b)` without the element loop), and elements
    # compared with == instead of the equals rule (the bool-element case).
    result = chk.compare_metric("events", {"equals": golden}, measured)
    assert result.verdict == chk.REGRESSED


def test_a_list_regression_says_which_element_moved():
    result = chk.compare_metric("events", {"equals": ["a", "b", "c"]}, ["a", "x", "c"])
    assert 'element 1 was "b", now "x"' in result.detail


def test_lists_of_other_length_regress_and_equal_lists_pass():
    assert chk.compare_metric("events", {"equals": []}, ["stopped: joint limit"]).verdict == chk.REGRESSED
    assert chk.compare_metric("events", {"equals": ["a"]}, ["a", "a"]).verdict == chk.REGRESSED
    assert chk.compare_metric("events", {"equals": ["a", [1, 2.5]]}, ["a", [1, 2.5]]).verdict == chk.OK


# --- rule: |measured − golden| ≤ max(abs, rel·|golden|) ------------------------------------------------------


def test_abs_and_rel_combine_as_a_maximum_not_a_sum():
    # abs = 1 and rel·|v| = 0.01·100 = 1: max allows 1, a sum would allow 2; 101.5 lies in between.
    # Kills: `allowed = abs + rel * |v|`.
    spec = {"value": 100.0, "abs": 1.0, "rel": 0.01}
    assert chk.compare_metric("m", spec, 101.5).verdict == chk.REGRESSED
    assert chk.compare_metric("m", spec, 98.5).verdict == chk.REGRESSED
    assert chk.compare_metric("m", spec, 101.0).verdict == chk.OK  # exactly at max(1, 1): inclusive


def test_the_looser_tolerance_wins():
    # Kills: `min(abs, rel·|v|)`, and either tolerance ignored when both are given.
    assert chk.compare_metric("m", {"value": 100.0, "abs": 2.0, "rel": 0.01}, 101.5).verdict == chk.OK  # abs wins
    assert chk.compare_metric("m", {"value": 100.0, "abs": 0.5, "rel": 0.01}, 100.9).verdict == chk.OK  # rel wins


def test_rel_is_relative_to_the_golden_value():
    # 10 % of the golden 100 allows 10; 10 % of the measured 110.5 would allow 11.05.
    # Kills: `rel * |measured|`.
    assert chk.compare_metric("m", {"value": 100.0, "rel": 0.1}, 110.5).verdict == chk.REGRESSED
    # rel·|v| of a negative golden value is still a positive allowance. Kills: `rel * v` without abs().
    assert chk.compare_metric("m", {"value": -100.0, "rel": 0.01}, -100.9).verdict == chk.OK


def test_the_regression_message_states_the_allowance():
    result = chk.compare_metric("iterations", {"value": 412, "abs": 2}, 342)
    assert result.message() == "iterations: expected 412 ± 2, measured 342: moved -70, allowed ± 2"


# --- rule: golden metrics missing from the run regress; new ones are reported, not failed -------------------


def test_a_golden_metric_missing_from_the_run_is_a_regression():
    # Kills: a metric absent from the run reported as "skipped" (not failed), which let a renamed
    # min_joint_margin pass the check.
    golden = {"metrics": {"converged": {"equals": True}, "min_joint_margin": {"min": 0.05}}}
    results = {r.metric: r for r in chk.compare(golden, {"converged": True, "min_joint_margin_rad": 0.07})}
    assert results["min_joint_margin"].verdict == chk.REGRESSED
    assert "missing from the run" in results["min_joint_margin"].detail
    assert results["min_joint_margin"].measured == ""


def test_an_ignored_metric_missing_from_the_run_is_still_a_regression():
    # "ignore" means "do not compare the value", not "the metric may disappear".
    results = chk.compare({"metrics": {"detection_error_px.max": {"ignore": True}}}, {})
    assert [r.verdict for r in results] == [chk.REGRESSED]


def test_a_metric_not_in_the_golden_file_is_new_and_does_not_fail():
    golden = {"metrics": {"converged": {"equals": True}}}
    results = chk.compare(golden, {"converged": True, "iterations": 3})
    assert [(r.metric, r.verdict) for r in results] == [("converged", chk.OK), ("iterations", chk.NEW)]
    assert not any(r.regressed for r in results)
    assert results[1].measured == "3"


# --- object metrics ------------------------------------------------------------------------------------------


def test_object_metrics_are_checked_key_by_key():
    flat = chk.flatten_metrics({"converged": True, "detection_error_px": {"mean": 0.08, "max": 0.26}, "events": []})
    assert flat == {"converged": True, "detection_error_px.mean": 0.08, "detection_error_px.max": 0.26, "events": []}
    golden = {"metrics": {"detection_error_px.mean": {"max": 0.2}, "detection_error_px.max": {"max": 0.5}}}
    results = {r.metric: r.verdict for r in chk.compare(golden, {**flat, "detection_error_px.max": 0.6})}
    assert results["detection_error_px.max"] == chk.REGRESSED and results["detection_error_px.mean"] == chk.OK


@pytest.mark.parametrize(
    ("spec", "text"),
    [
        ({"value": 412, "abs": 2}, "412 ± 2"),
        ({"value": 0.47, "rel": 0.001}, "0.47 ± 0.1%"),
        ({"value": 3}, "3 exactly"),
        ({"max": 1e-4}, "≤ 0.0001"),
        ({"value": 0.3, "abs": 0.1, "min": 0.25}, "0.3 ± 0.1, ≥ 0.25"),
        # both tolerances: either may hold (the looser wins). Kills: the " or " between them replaced.
        ({"value": 100, "abs": 1, "rel": 0.02}, "100 ± 1 or ± 2%"),
        ({"min": 0, "max": 1.5}, "≥ 0, ≤ 1.5"),
        ({"equals": True}, "= true"),
        ({"ignore": True}, "(ignored)"),
    ],
)
def test_expected_text(spec, text):
    assert chk.expected_text(spec) == text


@pytest.mark.parametrize(
    ("golden", "measured", "detail"),
    [
        (3, 4, "was 3, now 4"),
        (["a"], "a", 'was ["a"], now "a"'),  # only one side a list: no element count
        (["a"], ["a", "b"], 'was ["a"], now ["a", "b"] (1 element(s) expected, 2 measured)'),
        ([1, 2, 3], [1, 2, 4], "was [1, 2, 3], now [1, 2, 4] (element 2 was 3, now 4)"),
    ],
)
def test_an_equals_regression_says_what_it_was_and_what_it_is(golden, measured, detail):
    # Kills: the text replaced by None, either value left out, `and` → `or` between the two list tests.
    assert chk.compare_metric("m", {"equals": golden}, measured).detail == detail


# --- the whole result of each verdict, written by hand -------------------------------------------------------

MISSING = "missing from the run (renamed or removed? `--update` drops it from the golden file)"


@pytest.mark.parametrize(
    ("spec", "measured", "present", "result"),
    [
        (
            {"max": 1e-4},
            None,
            False,
            chk.MetricResult("m", "≤ 0.0001", "", chk.REGRESSED, MISSING, {"max": 1e-4}, None),
        ),
        ({"ignore": True}, 7, True, chk.MetricResult("m", "(ignored)", "7", chk.IGNORED, "", {"ignore": True}, 7)),
        ({"equals": [1]}, [1], True, chk.MetricResult("m", "= [1]", "[1]", chk.OK, "", {"equals": [1]}, [1])),
        (
            {"equals": 2},
            3,
            True,
            chk.MetricResult("m", "= 2", "3", chk.REGRESSED, "was 2, now 3", {"equals": 2}, 3),
        ),
        (
            {"min": 0.5},
            "x",
            True,
            chk.MetricResult("m", "≥ 0.5", '"x"', chk.REGRESSED, 'expected a number, got "x"', {"min": 0.5}, "x"),
        ),
        ({"value": 2, "abs": 1}, 3, True, chk.MetricResult("m", "2 ± 1", "3", chk.OK, "", {"value": 2, "abs": 1}, 3)),
    ],
    ids=["missing", "ignored", "equals-ok", "equals-regressed", "not-a-number", "value-ok"],
)
def test_each_verdict_carries_the_spec_the_measured_value_and_both_texts(spec, measured, present, result):
    # Kills: any field of a result (the metric's name, the expected or measured text, the detail, the spec, the
    # measured value) dropped or replaced by None / "XXXX" in one of compare_metric's returns; the reports
    # (check-report.json, JUnit) print exactly these fields.
    assert chk.compare_metric("m", spec, measured, present) == result


@pytest.mark.parametrize(
    ("golden", "measured"),
    [(0.5, 0.25), (0.5, float("nan")), (float("nan"), 0.5), (1.0, 2)],
    ids=["two-floats", "float-nan", "nan-float", "float-int"],
)
def test_equals_of_different_numbers_regresses(golden, measured):
    # Kills: `isinstance(a, float) and isinstance(b, float)` → `or` in the NaN test of `equal`, which made any
    # float "equal" to any other value.
    assert chk.compare_metric("m", {"equals": golden}, measured).verdict == chk.REGRESSED


def test_a_new_metric_says_it_is_not_in_the_golden_file():
    # Kills: the detail of a new metric replaced or dropped (shown in the verbose table and the JSON report).
    (result,) = chk.compare({"metrics": {}}, {"iterations": 3})
    assert result == chk.MetricResult("iterations", "", "3", chk.NEW, "not in the golden file", None, 3)


@pytest.mark.parametrize(
    ("spec", "measured", "verdict", "detail"),
    [
        ({"value": float("nan")}, 1.0, chk.REGRESSED, "was nan, now 1"),
        ({"value": float("nan")}, float("nan"), chk.OK, ""),
        ({"value": 1.0, "abs": 0.5}, float("nan"), chk.REGRESSED, "was 1, now nan"),
        ({"min": 0.05}, 0.04, chk.REGRESSED, "below min 0.05 by 0.01"),
        ({"max": 2.0}, 2.5, chk.REGRESSED, "above max 2 by 0.5"),
        ({"max": 2.0}, 2.0, chk.OK, ""),  # bounds are inclusive
        ({"value": 1.0, "min": 2.0, "max": 0.5}, 1.0, chk.REGRESSED, "below min 2 by 1; above max 0.5 by 0.5"),
    ],
    ids=["nan-golden", "nan-both", "nan-measured", "below-min", "above-max", "at-max", "both-bounds"],
)
def test_numeric_details_name_the_values_and_the_distance(spec, measured, verdict, detail):
    # Kills: the NaN test reading the measured value as None (a NaN golden value then crashes or passes), the
    # golden value left out of the NaN message, the bound left out of the min message, `min − x` → `min + x`
    # (0.05 + 0.04 = 0.09, not 0.01), and the problems of one metric not all reported.
    result = chk.compare_metric("m", spec, measured)
    assert (result.verdict, result.detail) == (verdict, detail)
