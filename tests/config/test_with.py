"""Scenario.with_ rebuilds only the tables it is given (a sweep plans thousands of variants): its copy must be
the one a file with those keys changed would give, and its refusals the same messages."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from vsredund.config import ConfigError, Scenario, load_scenario, scenario_paths

OVERRIDES: list[dict[str, Any]] = [
    {"controller.gain": 0.8},
    {"controller.gain": 0.8, "controller.projector": "classic"},
    {"controller": {"law": "norm", "e0": 0.05}},
    {"controller": {"e0": 0.05}, "controller.e1": 0.2},  # a table, then a dotted key of it: merged in order
    {"camera.start": [0.05, -0.02, 0.9, 5.0, -3.0, 12.0]},
    {"max_iterations": 300, "dt": 0.02, "tolerance": 2e-4},
    {"secondary.velocity": [0.0, 0.0, 0.0, 0.0, 0.0, 5.0]},
]
ARM_OVERRIDES: list[dict[str, Any]] = [
    {"joint_limits.rho": 0.2},
    {"joint_limits": None},
    {"robot.mode": "dynamic", "robot.gravity_compensation": False, "vision.features": "analytic"},
]
REFUSED: list[dict[str, Any]] = [
    {"controller.gain": -1.0},
    {"controller.gian": 0.8},
    {"controler.gain": 0.8},
    {"max_iterations": 1.5},
    {"dt": 0.0},
    {"camera.start": [0.0, 0.0, 0.9]},
    {"controller": {"e0": 0.5, "e1": 0.3}},  # e0 < e1 is a cross-key rule of the table
    {"vision.noise_px_std": 2.0},  # renamed key: the pointer, not "unknown"
]


def by_file(scenario: Scenario, overrides: dict[str, Any]) -> Scenario:
    """What a scenario file with these keys changed gives: the whole config as data, edited, parsed again
    (the documented meaning of with_, independent of how it is implemented)."""
    data = copy.deepcopy(scenario.to_mapping())
    for dotted, value in overrides.items():
        head, _, key = dotted.partition(".")
        if key:
            table = data.get(head)
            data[head] = {**(table if isinstance(table, dict) else {}), key: value}
        elif isinstance(value, dict) and isinstance(data.get(head), dict):
            data[head] = {**data[head], **value}
        else:
            data[head] = value
    return Scenario.from_mapping(data, path=scenario.path)


def refusal(make: Any) -> str:
    with pytest.raises(ConfigError) as info:
        make()
    return str(info.value)


@pytest.mark.parametrize("name", ["paper-case2b", "paper-case1a", "panda-jointlimit-large"])
def test_with_equals_the_edited_file(name):
    scenario = load_scenario(scenario_paths()[name])
    cases = OVERRIDES + (ARM_OVERRIDES if scenario.plant.is_arm else [])
    for overrides in cases:
        varied = scenario.with_(overrides)
        expected = by_file(scenario, overrides)
        assert varied == expected, overrides
        assert varied.to_mapping() == expected.to_mapping(), overrides
        assert varied.path == scenario.path


@pytest.mark.parametrize("overrides", REFUSED, ids=lambda o: next(iter(o)))
def test_with_refuses_like_the_edited_file(overrides):
    scenario = load_scenario(scenario_paths()["paper-case2b"])
    assert refusal(lambda: scenario.with_(overrides)) == refusal(lambda: by_file(scenario, overrides))


def test_a_table_of_a_free_camera_that_only_arms_have_is_refused():
    scenario = load_scenario(scenario_paths()["paper-case2b"])
    message = refusal(lambda: scenario.with_({"joint_limits.task": "iterative"}))
    assert message == refusal(lambda: by_file(scenario, {"joint_limits.task": "iterative"}))
    assert "only applies to arm plants" in message


def test_with_leaves_the_original_and_its_untouched_tables_alone():
    scenario = load_scenario(scenario_paths()["paper-case2b"])
    before = scenario.to_mapping()
    varied = scenario.with_({"controller.gain": 0.8})
    assert scenario.to_mapping() == before
    assert varied.controller.gain == 0.8 and scenario.controller.gain != 0.8
    assert varied.camera is scenario.camera  # not rebuilt: frozen, already checked


def test_to_mapping_of_some_keys_is_the_restriction_of_the_whole():
    scenario = load_scenario(scenario_paths()["panda-jointlimit-large"])
    whole = scenario.to_mapping()
    for keys in ({"controller"}, {"camera", "dt"}, {"joint_limits", "max_iterations"}, set()):
        assert scenario.to_mapping(keys) == {k: v for k, v in whole.items() if k in keys}
