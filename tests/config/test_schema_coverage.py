"""Every accepted key acts: for every key of the schema and every plant, changing it from the base value either
changes the run (trajectory.csv or metrics.json differ) or is refused with a message naming the key.

The keys come from the section declarations (vsredund.config.docs.SECTIONS, dataclasses.fields), so a new key
without an effect fails here. Short runs: analytic features on the arms, 30 iterations (3 when rendered).
"""

from __future__ import annotations

import dataclasses
import math
import typing
from enum import Enum
from typing import Any

import pytest

from vsredund.api import run
from vsredund.config import FeatureSource, Scenario, load_scenario, scenarios_dir
from vsredund.config.docs import SECTIONS
from vsredund.errors import ScenarioError

# Keys that only name or describe a run, by design: they are not meant to change it.
INFORMATIONAL = {"name", "description"}
# Keys that only act with rendered features; elsewhere they must be refused.
RENDERED_ONLY = {
    "camera.fovy",
    "camera.width",
    "camera.height",
    "vision.desired",
    "vision.noise_grey_std",
    "vision.blur_px",
    "vision.occluder_at",
    "vision.antialiasing",
}
# A changed value for keys whose default is None or whose value is a vector (the rest are derived below).
CHANGED: dict[str, Any] = {
    "tolerance": 1.0,  # above ||e|| at the start: converged at iteration 0
    "max_linear_speed": 0.01,  # m/s, below the speeds of every base run
    "max_angular_speed": 0.5,  # deg/s
    "target.pose": [0.45, 0.02, 0.001, 180, 0, 0],
    "camera.start": None,  # derived: the base start moved by 1 cm along x
    "camera.goal": None,
    "secondary.velocity": [0.0, 0.05, 0, 0, 0, 0],
    "secondary.joint_velocity": "joints",  # 0.05 rad/s on every joint
    "robot.seed": "seed",  # the home pose moved by 0.3 rad on the first joint
    "robot.start_joints": "home",  # the model's home pose
    "vision.occluder_at": 0.0,
    "joint_limits.max_correction": 0.01,
    "occluder.pose": [0.33, 0.03, 0.2, 0, 0, 0],  # 1 cm aside
    "occluder.velocity": [0.08, 0.01, 0.0],
    "occlusion_avoidance.margin_safe": 60.0,
    # plug-ins (tests/vsredund_test_plugins.py, importable: tests/ is on sys.path)
    "secondary.tasks": ["vsredund_test_plugins:side_step"],
    "controller.feature_task": "vsredund_test_plugins:first_point_twice",
    "controller.custom": "vsredund_test_plugins:faster_controller",
    "robot.gravity_compensation": False,  # varied in the dynamic mode, the only one where it acts
}
ARMS = ("panda", "ur5")
# Keys that act only once a joint is deep in its band, late in the run: varied over the whole run.
LATE = {"joint_limits.recovery_gain", "joint_limits.pivot_floor"}
OBSTACLE_TABLES = ("obstacles", "obstacle_avoidance")  # they act only near an obstacle: the whole run
# they act once the disc is in view (iteration 10) and near a corner (from iteration ~20): 60 iterations of the
# rendered occluder pair (on the UR5 the Panda's file with plant = "ur5")
OCCLUSION_TABLES = ("occluder", "occlusion_avoidance")
# [[obstacles]] is an array of tables: its keys are varied in the first entry (a sphere on the free camera,
# where the table is refused anyway)
A_SPHERE = {"shape": "sphere", "size": [0.02], "pose": [0.5, 0.0, 0.4, 0, 0, 0]}


def _base(plant: str, key: str) -> Scenario:
    """The run a key is varied in: case 2b (a secondary task, ||e|| crossing [e0, e1]); joint-limit keys in
    the large-operator joint-limit case of the arm, with the task the key belongs to."""
    table = key.partition(".")[0] if "." in key else ""
    if table in OBSTACLE_TABLES and plant in ARMS:
        return load_scenario(scenarios_dir() / f"{plant}-obstacle-large.toml")
    if table in OCCLUSION_TABLES and plant in ARMS:
        scenario = load_scenario(scenarios_dir() / "panda-occluder-large.toml")
        return scenario.with_(plant=plant, max_iterations=60)
    if table == "joint_limits" and plant in ARMS:
        scenario = load_scenario(scenarios_dir() / f"{plant}-jointlimit-large.toml")
        if key == "joint_limits.gain":
            scenario = scenario.with_(joint_limits={"task": "gradient"})
    else:
        name = "paper-case2b" if plant == "free-camera" else f"{plant}-case2b"
        scenario = load_scenario(scenarios_dir() / f"{name}.toml")
    rendered = plant in ARMS and (key in RENDERED_ONLY or key == "controller.depth")
    features = FeatureSource.RENDERED if rendered else FeatureSource.ANALYTIC
    overrides: dict[str, Any] = {} if key in LATE else {"max_iterations": 3 if rendered else 30}
    if plant in ARMS:
        overrides["vision.features"] = features.value
        if key == "robot.gravity_compensation":
            overrides["robot.mode"] = "dynamic"
    return scenario.with_(overrides)


def _keys() -> list[tuple[str, Any]]:
    """(dotted TOML key, annotation) of every key of the schema."""
    keys = []
    for section in SECTIONS:
        hints = typing.get_type_hints(section)
        for f in dataclasses.fields(section):
            if f.metadata.get("internal") or "Config" in str(hints[f.name]):
                continue
            key = f.metadata.get("key") or f.name
            keys.append((f"{section.TABLE}.{key}" if section.TABLE else key, hints[f.name]))
    return keys


# every key but those that name the run (INFORMATIONAL) or select the plant: the knobs of a run
_KNOBS = [(key, annotation) for key, annotation in _keys() if key not in INFORMATIONAL and key != "plant"]


def _obstacle_changes(scenario: Scenario, key: str) -> dict[str, Any]:
    """The whole [[obstacles]] array with key changed in its first entry (shape: a box of the sphere's size)."""
    entries = scenario.to_mapping()["obstacles"] or [A_SPHERE]
    first, leaf = dict(entries[0]), key.partition(".")[2]
    if leaf == "shape":
        first |= {"shape": "box", "size": [first["size"][0]] * 3}
    elif leaf == "size":
        first["size"] = [first["size"][0] * 1.5]
    elif leaf == "pose":
        first["pose"] = [first["pose"][0] + 0.01, *first["pose"][1:]]
    else:
        assert leaf == "velocity", f"{key}: add how to change it"
        first["velocity"] = [0.0, 0.0, 0.02]
    return {"obstacles": [first, *entries[1:]]}


def _current(scenario: Scenario, key: str) -> Any:
    head, _, tail = key.partition(".")
    data = scenario.to_mapping()
    return data.get(head) if not tail else (data.get(head) or {}).get(tail)


def _changed_values(scenario: Scenario, key: str, annotation: Any) -> list[Any]:
    """One or more values different from the base's (every other member for an enum)."""
    current = _current(scenario, key)
    if key in CHANGED:
        value = CHANGED[key]
        if key in ("camera.start", "camera.goal"):
            return [[current[0] + 0.01, *current[1:]]]
        if value in ("joints", "seed", "home"):
            if not scenario.plant.is_arm:
                return [[0.1] * 6]  # any joint vector: the free camera has no joints (refused)
            from vsredund.robot.kinematics import ArmKinematics

            kin = ArmKinematics(scenario.plant.value)
            if value == "joints":
                return [[0.05] * kin.n]
            q = kin.q_home.tolist()
            return [q if value == "home" else [q[0] + 0.3, *q[1:]]]
        return [value]
    inner = typing.get_args(annotation)[0] if type(None) in typing.get_args(annotation) else annotation
    if isinstance(inner, type) and issubclass(inner, Enum):
        return [m.value for m in inner if m.value != current]
    if inner is int:
        return [current * 2 if key != "max_iterations" else current - 10]
    if inner is float:
        special = {
            "controller.e1": 0.45,
            "controller.e0": 0.2,
            "joint_limits.rho": 0.3,
            "joint_limits.pivot_floor": 0.5,
        }
        return [special.get(key, current * 0.8 if current else 0.5)]
    raise AssertionError(f"{key}: no changed value known for {annotation!r}: add one to CHANGED")


def _outputs(scenario: Scenario, out) -> tuple[bytes, bytes]:
    paths = run(scenario).write(out)
    by_name = {p.name: p.read_bytes() for p in paths}
    return by_name["trajectory.csv"], by_name["metrics.json"]


_BASE_OUTPUTS: dict[tuple[str, str], tuple[bytes, bytes]] = {}


@pytest.mark.parametrize("plant", ["free-camera", *ARMS])
@pytest.mark.parametrize(("key", "annotation"), _KNOBS, ids=[k for k, _ in _KNOBS])
def test_every_key_changes_the_run_or_is_refused(plant, key, annotation, tmp_path):
    base = _base(plant, key)
    if plant in ARMS and key in RENDERED_ONLY and "occluder" not in key and key != "vision.desired":
        # also refused without rendered features
        with pytest.raises(ScenarioError, match=key.split(".")[1]):
            base.with_({"vision.features": "analytic", key: _changed_values(base, key, annotation)[0]})
    signature = (base.name, repr(base.to_mapping()))
    obstacle_entry = key.startswith("obstacles.")
    for value in [None] if obstacle_entry else _changed_values(base, key, annotation):
        changes = _obstacle_changes(base, key) if obstacle_entry else {key: value}
        if key.startswith("joint_limits.") and base.joint_limits is None:  # the table needs its task
            changes["joint_limits.task"] = "gradient" if key == "joint_limits.gain" else "iterative"
        if key.startswith("occluder.") and base.occluder is None:  # a whole disc (refused on the free camera)
            changes = {"occluder.pose": A_SPHERE["pose"], "occluder.radius": 0.01, **changes}
        try:
            varied = base.with_(changes)
            varied_out = _outputs(varied, tmp_path / "varied")
        except ScenarioError as exc:
            table, _, leaf = key.rpartition(".")
            arm_only = any(f"{t} only applies" in str(exc) for t in (f"[{table}]", f"[[{table}]]"))
            named = leaf in str(exc) or (table and arm_only)  # a whole arm-only table
            assert named, f"{key} = {value!r} refused without naming the key: {exc}"
            continue
        if signature not in _BASE_OUTPUTS:
            _BASE_OUTPUTS[signature] = _outputs(base, tmp_path / "base")
        assert varied_out != _BASE_OUTPUTS[signature], f"{plant}: {key} = {value!r} is accepted and changes nothing"


@pytest.mark.parametrize("plant", ARMS)
def test_arm_camera_twist_stays_within_the_speed_bounds(plant):
    """The issue's case: max_linear_speed on an arm used to be accepted and ignored (max_speed 0.163 m/s)."""
    scenario = load_scenario(scenarios_dir() / "panda-case3e-analytic.toml").with_(
        plant=plant, max_iterations=100, max_linear_speed=0.02, max_angular_speed=2.0
    )
    result = run(scenario)
    m = result.metrics
    assert m["max_speed"] <= 0.02 * (1 + 1e-12) and m["max_angular_speed"] <= math.radians(2.0) * (1 + 1e-12)
    assert result.trajectory["saturation_scale"].min() < 0.5  # the bound acted, on the whole q̇
