"""Default tolerances, each expectation read off the table in tests/golden/README.md."""

from __future__ import annotations

import pytest

from vsredund import check as chk
from vsredund.config import load_scenario, scenario_paths

KW = {"converged": True, "tolerance": 1e-4}


@pytest.mark.parametrize(
    ("metric", "value", "kind", "spec"),
    [
        ("converged", True, chk.DETERMINISTIC, {"equals": True}),
        ("events", [], chk.RENDERED, {"equals": []}),
        ("stop_reason", None, chk.DETERMINISTIC, {"equals": None}),
        ("iterations", 400, chk.DETERMINISTIC, {"value": 400, "abs": 2}),
        ("iterations", 400, chk.RENDERED, {"value": 400, "abs": 20}),  # 5 % of 400
        ("iterations", 100, chk.RENDERED, {"value": 100, "abs": 10}),  # 5 % is 5, at least 10
        ("band_iterations", 50, chk.DETERMINISTIC, {"value": 50, "abs": 1}),
        ("band_iterations", 200, chk.RENDERED, {"value": 200, "abs": 20}),  # 10 %
        ("fallback_iterations", 3, chk.DETERMINISTIC, {"value": 3, "abs": 0}),
        ("fallback_iterations", 3, chk.RENDERED, {"value": 3, "abs": 2}),
        ("lost_count", 7, chk.DETERMINISTIC, {"value": 7, "abs": 1}),
        ("some_integer", 7, chk.DETERMINISTIC, {"value": 7, "abs": 0}),
        ("final_error_norm", 9e-5, chk.RENDERED, {"max": 1e-4}),  # converged: below the scenario's tolerance
        ("min_error_norm", 9e-5, chk.DETERMINISTIC, {"max": 1e-4}),
        ("secondary_share", 0.0595612345, chk.DETERMINISTIC, {"value": 0.0595612, "abs": 0.002}),
        ("secondary_share", 0.06, chk.RENDERED, {"value": 0.06, "abs": 0.02}),
        ("detection_error_px.max", 0.12, chk.RENDERED, {"max": 0.24}),
        ("detection_error_px.max", 0.02, chk.RENDERED, {"max": 0.1}),  # at least 0.1 px
        ("min_joint_margin", 0.3, chk.RENDERED, {"min": 0.15}),
        ("min_joint_margin", 0.3, chk.DETERMINISTIC, {"value": 0.3, "rel": 0.001}),
        ("max_speed", 0.515994, chk.RENDERED, {"value": 0.515994, "rel": 0.05}),
        ("max_angular_speed", 4e-15, chk.DETERMINISTIC, {"value": 4e-15, "abs": 1e-9}),  # round-off floor
        ("max_angular_speed", 1e-6, chk.RENDERED, {"value": 1e-6, "abs": 1e-6}),
        ("max_speed", float("inf"), chk.DETERMINISTIC, {"equals": float("inf")}),
        # the cases below kill surviving mutants of default_spec (tests/MUTATION.md): the factors and floors
        # of the rendered integer tolerances, the significant digits of the px and margin bounds, a zero
        # margin, and the round-off floor at its boundary (1e-3 · 1e-6 = 1e-9 exactly: rel, not abs)
        ("fallback_iterations", 50, chk.RENDERED, {"value": 50, "abs": 5}),  # 10 %, not 0.1 / 50
        ("lost_count", 20, chk.RENDERED, {"value": 20, "abs": 5}),  # 10 % is 2, at least 5
        ("some_integer", 7, chk.RENDERED, {"value": 7, "abs": 2}),  # 10 % is 1, at least 2
        ("some_integer", 50, chk.RENDERED, {"value": 50, "abs": 5}),  # 10 %
        ("detection_error_px.mean", 0.1234, chk.RENDERED, {"max": 0.25}),  # 2 × 0.1234 to two digits
        ("min_joint_margin", 0.3456, chk.RENDERED, {"min": 0.17}),  # 0.5 × 0.3456 to two digits
        ("min_joint_margin", 0.0, chk.RENDERED, {"value": 0.0, "abs": 1e-6}),  # no lower bound of 0
        ("max_speed", 1e-6, chk.DETERMINISTIC, {"value": 1e-6, "rel": 1e-3}),
    ],
)
def test_default_spec(metric, value, kind, spec):
    assert chk.default_spec(metric, value, kind, **KW) == spec


def test_a_diverged_final_error_gets_a_relative_tolerance_not_the_bound():
    spec = chk.default_spec("final_error_norm", 3e-3, chk.DETERMINISTIC, converged=False, tolerance=1e-4)
    assert spec == {"value": 0.003, "rel": 0.001}


def test_scenario_kind_follows_the_vision_table_or_the_metrics():
    paths = scenario_paths()
    assert chk.scenario_kind(load_scenario(paths["paper-case2b"])) == chk.DETERMINISTIC
    assert chk.scenario_kind(load_scenario(paths["panda-case3e"])) == chk.RENDERED
    free = load_scenario(paths["paper-case2b"])
    assert chk.scenario_kind(free, {"detection_error_px.max": 0.2}) == chk.RENDERED
