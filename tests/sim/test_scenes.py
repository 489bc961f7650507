"""mujoco_menagerie's scene test, for every robot under models/: the scene compiles, has no contact at home,
holds still in the home pose with the velocity servos commanding zero and the controller's gravity
feed-forward, and MuJoCo raises no warning while stepping it."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vsredund.robot import ArmKinematics, load_description
from vsredund.robot.paths import available_robots
from vsredund.sim.mujoco import MujocoArm
from vsredund.sim.mujoco.scene import HOME_KEY, build_scene

N_STEPS = 500  # 0.5 s at the 1 ms physics step: many servo time constants
# Gravity is compensated (Pinocchio's g(q)) and nothing moves at rest: the arm may only drift by round-off.
HOLD_TOLERANCE_RAD = 1e-6


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number > 0}


def test_every_robot_has_a_scene() -> None:
    assert {"panda", "ur5"} <= set(available_robots())


@pytest.mark.parametrize("robot", available_robots())
def test_scene_spec_steps_at_home_without_warnings(robot: str) -> None:
    """The spec alone (placeholder servo gains), from its home keyframe, stepped with plain MuJoCo calls, its
    gravity cancelled by MuJoCo's own bias forces at rest (the spec itself compensates nothing)."""
    desc = load_description(robot)
    model = build_scene(desc, physics_dt_s=0.001).compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, HOME_KEY))
    np.testing.assert_array_equal(data.qpos, desc.q_home)
    np.testing.assert_array_equal(data.ctrl, np.zeros(model.nu))
    mujoco.mj_forward(model, data)
    assert data.ncon == 0
    data.qfrc_applied[:] = data.qfrc_bias  # = g(q_home) at q̇ = 0
    mujoco.mj_step(model, data, N_STEPS)
    assert _warnings(data) == {}
    assert np.max(np.abs(data.qpos - desc.q_home)) < HOLD_TOLERANCE_RAD
    assert np.max(np.abs(data.qvel)) < HOLD_TOLERANCE_RAD


@pytest.mark.parametrize("robot", available_robots())
def test_simulator_holds_home_with_zero_velocity_commands(robot: str) -> None:
    """The same through MujocoArm, with the real servo gains kv = M_ii(q)/τ and Pinocchio's gravity torque."""
    with MujocoArm(robot) as arm:
        gravity = ArmKinematics(arm.description).gravity_torque
        q_home = arm.description.q_home
        arm.set_q(q_home)
        for _ in range(N_STEPS // 20):
            result = arm.step_dynamic(np.zeros(arm.n), 20 * arm.physics_dt_s, gravity)
        assert arm.warning_counts() == {}
        assert np.max(np.abs(result.q - q_home)) < HOLD_TOLERANCE_RAD
        assert np.max(np.abs(result.qdot)) < HOLD_TOLERANCE_RAD
