"""Every setting of the Scenario schema is honoured by the compiled engine or refused with a reason.

The schema is walked programmatically (every key of every table, nested tables included) and each key must
have an entry in HANDLING: a key added to the schema without one fails here, so the compiled engine cannot
silently ignore a new setting (as it ignored max_command_* before issue 23).
"""

from __future__ import annotations

import dataclasses
import re
import typing
from typing import Any

import numpy as np
import pytest

from vsredund.build import build_loop
from vsredund.config import ConfigError, Scenario, describe, load_scenario, scenario_paths
from vsredund.config.fields import Section
from vsredund.kernel import NUMBA_AVAILABLE, free_camera_run, run_free_camera_compiled, unsupported

# How a key is handled on a free-camera scenario:
HONOURED = "honoured"  # the value changes the compiled trajectory, and exactly as it changes the numpy one
NO_EFFECT = "no effect"  # naming only: neither engine's trajectory changes
REFUSED = "refused"  # unsupported() gives the reason (the numpy reference runs it)
NOT_FREE_CAMERA = "not free camera"  # the schema itself refuses the value on a free-camera scenario (ConfigError)
ARM_TABLE = "arm table"  # a key of a table that a free-camera scenario cannot have at all (ConfigError)

PLUGIN = "mypkg.parts:factory"  # never imported: unsupported() reads the scenario only
HANDLING: dict[str, list[tuple[str, Any]]] = {
    "name": [(NO_EFFECT, "another-name")],
    "plant": [(REFUSED, "panda"), (REFUSED, "ur5")],
    "description": [(NO_EFFECT, "another description")],
    "dt": [(HONOURED, 0.02)],
    "max_iterations": [(HONOURED, 100)],
    "tolerance": [(HONOURED, 1e-3)],
    "max_linear_speed": [(HONOURED, 0.05)],
    "max_angular_speed": [(HONOURED, 1.0)],
    "max_command_linear_speed": [(HONOURED, 0.3)],
    "max_command_angular_speed": [(HONOURED, 1.5)],
    "max_command_joint_speed": [(NOT_FREE_CAMERA, 5.0)],
    "target.side": [(HONOURED, 0.15)],
    "target.pose": [(NOT_FREE_CAMERA, [0.45, 0.0, 0.0, 180.0, 0.0, 0.0])],
    "camera.start": [(HONOURED, [-0.1, 0.1, 1.1, 0.0, 0.0, 10.0])],
    "camera.goal": [(HONOURED, [0.0, 0.0, 0.6, 0.0, 0.0, 0.0])],
    "camera.fovy": [(NOT_FREE_CAMERA, 50.0)],
    "camera.width": [(NOT_FREE_CAMERA, 640)],
    "camera.height": [(NOT_FREE_CAMERA, 480)],
    "controller.law": [(HONOURED, "blend")],
    "controller.projector": [(HONOURED, "classic")],
    "controller.gain": [(HONOURED, 0.8)],
    "controller.gain_schedule": [(HONOURED, "beta"), (HONOURED, "error-norm")],
    "controller.e0": [(HONOURED, 0.05)],
    "controller.e1": [(HONOURED, 0.5)],
    "controller.switch": [(HONOURED, "visp")],
    "controller.depth": [(HONOURED, "desired"), (HONOURED, "mean"), (NOT_FREE_CAMERA, "estimated")],
    "controller.feature_task": [(REFUSED, PLUGIN)],
    "controller.custom": [(REFUSED, PLUGIN)],
    "secondary.velocity": [(HONOURED, [0.0, 0.1, 0.0, 0.0, 0.0, 5.0])],
    "secondary.joint_velocity": [(NOT_FREE_CAMERA, [0.1] * 6)],
    "secondary.tasks": [(REFUSED, [PLUGIN])],
    "robot.seed": [(NOT_FREE_CAMERA, [0.0] * 7)],
    "robot.start_joints": [(NOT_FREE_CAMERA, [0.0] * 7)],
    "robot.mode": [(NOT_FREE_CAMERA, "dynamic")],
    "robot.gravity_compensation": [(NOT_FREE_CAMERA, True)],  # with robot.mode = "dynamic" (CONTEXT)
    "vision.features": [(NOT_FREE_CAMERA, "analytic")],
    "vision.desired": [(NOT_FREE_CAMERA, "taught")],
    "vision.noise_grey_std": [(NOT_FREE_CAMERA, 2.0)],
    "vision.blur_px": [(NOT_FREE_CAMERA, 1.0)],
    "vision.occluder_at": [(NOT_FREE_CAMERA, 1.0)],
    "vision.antialiasing": [(NOT_FREE_CAMERA, "none")],
    **{
        f"{table}.{key}": [(ARM_TABLE, None)]
        for table, keys in {
            "joint_limits": (
                "task",
                "rho",
                "rho1",
                "lambda_tune",
                "recovery_gain",
                "pivot_floor",
                "max_correction",
                "gain",
            ),
            "obstacles": ("shape", "size", "pose", "velocity"),
            "obstacle_avoidance": ("d_safe", "d_critical", "lambda_tune", "recovery_gain", "pivot_floor"),
            "occluder": ("pose", "radius", "at", "velocity"),
            "occlusion_avoidance": ("margin_safe", "margin_critical", "lambda_tune", "recovery_gain", "pivot_floor"),
        }.items()
        for key in keys
    },
}
# keys a value is valid only with (on an arm)
CONTEXT: dict[str, dict[str, Any]] = {"robot.gravity_compensation": {"robot.mode": "dynamic"}}
# the smallest valid form of each arm-only table (its required keys), to which one key at a time is added
_WORLD_POSE = [0.45, 0.0, 0.3, 180.0, 0.0, 0.0]
MINIMAL_TABLE: dict[str, dict[str, Any]] = {
    "joint_limits": {"task": "iterative"},
    "obstacles": {"shape": "sphere", "size": [0.05], "pose": _WORLD_POSE},
    "obstacle_avoidance": {},
    "occluder": {"pose": _WORLD_POSE, "radius": 0.05},
    "occlusion_avoidance": {},
}
# a value for each optional key of those tables (every one is valid on an arm with the minimal table)
ARM_TABLE_VALUE: dict[str, Any] = {
    "joint_limits.rho1": 0.4,
    "joint_limits.max_correction": 1.0,
    "obstacles.velocity": [0.0, 0.01, 0.0],
    "occluder.velocity": [0.0, 0.01, 0.0],
}


def _sections(cls: type[Section], prefix: str = "") -> list[tuple[str, type[Section], str]]:
    """(dotted table name, section class, field name) of every table reachable from `cls`, recursively."""
    found = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        candidates = [tp, *typing.get_args(tp)]  # T, T | None, tuple[T, ...]
        for candidate in candidates:
            for inner in (candidate, *typing.get_args(candidate)):
                if isinstance(inner, type) and issubclass(inner, Section):
                    name = prefix + f.name
                    found.append((name, inner, f.name))
                    found.extend(_sections(inner, name + "."))
                    break
            else:
                continue
            break
    return found


def schema_keys() -> list[str]:
    keys = [row.key for row in describe(Scenario)]
    for table, section, field_name in _sections(Scenario):
        assert section.TABLE == field_name, f"[{section.TABLE}] is reached as Scenario.{field_name}"
        keys += [f"{table}.{row.key}" for row in describe(section)]
    return keys


def test_every_key_of_the_schema_has_a_handling_and_no_other_key_does():
    keys = schema_keys()
    assert len(keys) == len(set(keys))
    missing = [k for k in keys if k not in HANDLING]
    assert not missing, f"keys with no compiled-engine handling in HANDLING: {missing}"
    stale = [k for k in HANDLING if k not in keys]
    assert not stale, f"HANDLING names keys the schema does not have: {stale}"


def test_the_walk_reaches_nested_and_array_tables():
    keys = schema_keys()
    assert {"dt", "controller.gain", "obstacles.shape", "occluder.at", "vision.features"} <= set(keys)


CASES = [(key, how, value) for key, entries in HANDLING.items() for how, value in entries]
BASE = "paper-case2b"  # classic law + P_lambda with a secondary twist: every free-camera setting acts on it


def _base() -> Scenario:
    return load_scenario(scenario_paths()[BASE])


def _variant(key: str, value: Any) -> Scenario:
    return _base().with_({**CONTEXT.get(key, {}), key: value})


def _compiled(scenario: Scenario):
    return run_free_camera_compiled(free_camera_run(scenario))


def _outcome(t) -> tuple[int, bool, str | None, list[str]]:
    return len(t), t.converged, t.stop_reason, list(t.events)


@pytest.mark.skipif(not NUMBA_AVAILABLE, reason="the compiled engine needs numba")
@pytest.mark.parametrize(("key", "how", "value"), [c for c in CASES if c[1] == HONOURED], ids=str)
def test_an_honoured_key_changes_the_compiled_run_as_it_changes_the_numpy_one(key, how, value):
    scenario = _variant(key, value)
    assert unsupported(scenario) is None
    compiled, reference = _compiled(scenario), build_loop(scenario).run()
    assert _outcome(compiled) == _outcome(reference)
    # the kernel's arithmetic is the reference's to round-off (tests/kernel/test_kernel.py: 1e-12 per row);
    # 1e-9 leaves room for its growth over a non-chaotic run of a few hundred iterations
    np.testing.assert_allclose(compiled.data, reference.data, rtol=0, atol=1e-9)
    unchanged = _compiled(_base())
    assert compiled.data.shape != unchanged.data.shape or not np.array_equal(compiled.data, unchanged.data), (
        f"{key} = {value!r} changed nothing in the compiled run"
    )


@pytest.mark.skipif(not NUMBA_AVAILABLE, reason="the compiled engine needs numba")
@pytest.mark.parametrize(("key", "how", "value"), [c for c in CASES if c[1] == NO_EFFECT], ids=str)
def test_a_naming_key_changes_neither_engine(key, how, value):
    scenario = _variant(key, value)
    np.testing.assert_array_equal(_compiled(scenario).data, _compiled(_base()).data)
    np.testing.assert_array_equal(build_loop(scenario).run().data, build_loop(_base()).run().data)


@pytest.mark.parametrize(("key", "how", "value"), [c for c in CASES if c[1] == REFUSED], ids=str)
def test_a_refused_key_makes_the_kernel_give_its_reason(key, how, value):
    scenario = _variant(key, value)
    reason = unsupported(scenario)
    assert isinstance(reason, str) and reason
    with pytest.raises(ValueError, match=re.escape(f"the compiled kernel cannot run this scenario: {reason}")):
        free_camera_run(scenario)


@pytest.mark.parametrize(("key", "how", "value"), [c for c in CASES if c[1] == NOT_FREE_CAMERA], ids=str)
def test_a_key_of_arms_or_images_is_refused_by_the_schema_on_the_free_camera(key, how, value):
    with pytest.raises(ConfigError, match="arm"):
        _variant(key, value)


@pytest.mark.parametrize(("key", "how", "value"), [c for c in CASES if c[1] == ARM_TABLE], ids=str)
def test_a_key_of_an_arm_only_table_is_refused_by_the_schema_on_the_free_camera(key, how, value):
    table, _, name = key.partition(".")
    section = next(cls for dotted, cls, _ in _sections(Scenario) if dotted == table)
    default = next((f.default for f in dataclasses.fields(section) if f.metadata.get("key", f.name) == name), None)
    entry = {**MINIMAL_TABLE[table], name: ARM_TABLE_VALUE.get(key, MINIMAL_TABLE[table].get(name, default))}
    if entry[name] is None or entry[name] is dataclasses.MISSING:
        del entry[name]
    value = [entry] if table == "obstacles" else entry
    with pytest.raises(ConfigError, match="arm"):
        _base().with_({table: value})
    # the same table is valid on an arm (rendered features, the default): the refusal is the free camera's
    needs = {
        "obstacle_avoidance": {"obstacles": [MINIMAL_TABLE["obstacles"]]},
        "occlusion_avoidance": {"occluder": MINIMAL_TABLE["occluder"]},
    }
    _base().with_({"plant": "panda", **needs.get(table, {}), table: value})
