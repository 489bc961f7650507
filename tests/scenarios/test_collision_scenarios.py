"""The arm's own world (issue 11, item 2): docs-example UR5 scenarios that drive a link or the camera below the
floor, into the target board or into the arm itself stop safely — reason naming the link, nothing applied,
servos halted — and no bundled scenario trips the check."""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from vsredund.build import build_loop
from vsredund.config import load_scenario, parse_scenario
from vsredund.metrics import compute_metrics
from vsredund.resources import bundled_scenario_paths
from vsredund.robot.kinematics import ArmKinematics

# The docs' arm example (docs/reference/scenario-format.md), analytic features so that only the geometry matters.
_README_UR5: dict[str, Any] = {
    "name": "my-ur5",
    "plant": "ur5",
    "target": {"side": 0.12},
    "camera": {"start": [0.05, -0.04, 0.55, 5, -5, 20], "goal": [0.0, 0.0, 0.3, 0, 0, 0]},
    "controller": {"law": "blend", "projector": "switched", "gain_schedule": "beta"},
    "secondary": {"velocity": [0.06, 0, 0, 0, 0, 0]},
    "vision": {"features": "analytic"},
}


def _run(changes: dict[str, dict[str, Any]]):
    raw = copy.deepcopy(_README_UR5)
    for table, keys in changes.items():
        raw.setdefault(table, {}).update(keys)
    loop = build_loop(parse_scenario(raw, "test"))
    trajectory = loop.run()
    return loop, compute_metrics(trajectory)


def _assert_clear(loop) -> None:
    """Nothing applied: the arm is where the last applied command left it, clear of everything."""
    plant = loop.plant
    assert plant.collisions.first_contact(plant.q) is None


def test_board_face_up_puts_the_arm_under_the_floor_at_the_start():
    """The issue's case: the board the other way up (θu = 0) is seen only from under the floor."""
    loop, m = _run({"target": {"pose": [0.45, 0.0, 0.001, 0, 0, 0]}, "camera": {"start": [0, 0, 0.3, 0, 0, 0]}})
    assert not m["converged"]
    assert m["stop_reason"].startswith("collision: link wrist_2_link below the floor")
    assert m["stop_reason"].endswith("at iteration 0")
    # independently of MuJoCo: Pinocchio puts the camera 0.3 m below the board, i.e. under the floor
    kin = ArmKinematics("ur5")
    assert kin.camera_pose_and_jacobian(loop.plant.q)[0][2, 3] < -0.25


def test_a_goal_low_over_the_floor_drives_the_wrist_into_it_and_the_command_is_not_applied():
    """A board standing upright 4 cm above the floor: the horizontal camera must come down to its centre,
    the wrist (radius ~4.5 cm about the tool axis) reaches the floor on the way."""
    loop, m = _run({"target": {"pose": [0.7, 0.0, 0.04, 0, 90, 0]}, "camera": {"start": [0, 0.15, 0.4, 0, 0, 0]}})
    assert not m["converged"]
    assert "below the floor" in m["stop_reason"] and "link wrist_" in m["stop_reason"]
    assert "command not applied" in m["stop_reason"]
    _assert_clear(loop)


def test_the_dynamic_arm_is_stopped_after_the_period_and_its_servos_halted():
    """Physics cannot be undone: the contact is found after the period, then zero velocity goes to the servos
    (they held the last command, non-zero, until the stop)."""
    changes = {"target": {"pose": [0.7, 0.0, 0.04, 0, 90, 0]}, "camera": {"start": [0, 0.15, 0.4, 0, 0, 0]}}
    loop, m = _run({**changes, "robot": {"mode": "dynamic"}})
    assert "below the floor" in m["stop_reason"] and "command not applied" not in m["stop_reason"]
    assert np.all(loop.plant.sim.data.ctrl == 0.0)
    assert np.any(loop.plant.sim.data.qvel != 0.0)  # it was moving: the zero command is the halt's, not a rest


def test_a_board_between_the_base_and_the_camera_is_hit_by_the_arm():
    """An upright board facing away from the robot: the camera sees it from beyond, so the arm goes through it."""
    _, m = _run({"target": {"pose": [0.35, 0.0, 0.2, 0, -90, 0]}, "camera": {"start": [0, 0, 0.3, 0, 0, 0]}})
    assert not m["converged"]
    assert m["stop_reason"].startswith("collision: link upper_arm_link hits the target board")


def test_an_elbow_folded_onto_the_upper_arm_is_a_self_collision():
    """Elbow at 3.0 rad (limit π): the wrist folds back onto the upper arm (links not joined by a joint)."""
    q = [0.0, -1.5707963267948966, 3.0, -1.5707963267948966, -1.5707963267948966, 0.0]
    _, m = _run({"robot": {"start_joints": q}})
    assert not m["converged"]
    assert m["stop_reason"].startswith("collision: self-collision: link upper_arm_link and link wrist_1_link")
    assert m["iterations"] == 0


_ARM_SCENARIOS = sorted(name for name, path in bundled_scenario_paths().items() if load_scenario(path).plant.is_arm)


@pytest.mark.slow
@pytest.mark.parametrize("name", _ARM_SCENARIOS)
def test_no_bundled_arm_scenario_trips_the_floor_board_or_self_collision_check(run_scenario, name):
    reason = compute_metrics(run_scenario(name))["stop_reason"] or ""
    assert not any(word in reason for word in ("below the floor", "target board", "self-collision"))
