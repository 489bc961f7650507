"""The dynamic mode as a real arm has it: torque limits from the URDF, model-based gravity compensation,
contacts with adjacent links filtered, servo gains stable over the workspace, the logged twist over the period."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from vsredund.config import ConfigError, Scenario
from vsredund.robot import ArmKinematics
from vsredund.robot.paths import available_robots
from vsredund.sim.mujoco import MujocoArm
from vsredund.sim.mujoco.scene import ROBOT_PREFIX
from vsredund.spatial import inverse

ROBOTS = available_robots()


@pytest.fixture(scope="module", params=ROBOTS)
def pair(request: pytest.FixtureRequest):
    arm = MujocoArm(request.param)
    yield arm, ArmKinematics(arm.description)
    arm.close()


def _free_configurations(arm: MujocoArm, kin: ArmKinematics, count: int, seed: int) -> list[np.ndarray]:
    """Random configurations in the joint-limit box where nothing touches (no link in the floor)."""
    rng = np.random.default_rng(seed)
    found: list[np.ndarray] = []
    while len(found) < count:
        q = kin.random_configuration(rng)
        arm.set_q(q)
        if not arm.contacts():
            found.append(q)
    return found


def test_effort_limits_are_the_urdf_ones_read_by_pinocchio(pair) -> None:
    """MuJoCo's URDF import and Pinocchio's parser, two readings of the same <limit effort>."""
    arm, kin = pair
    assert np.all(arm.model.actuator_forcelimited == 1)
    np.testing.assert_array_equal(arm.effort_limit_Nm, kin.tau_max)
    np.testing.assert_array_equal(arm.model.actuator_forcerange[:, 0], -kin.tau_max)


def test_applied_torques_never_exceed_the_limits_and_saturation_is_reported(pair) -> None:
    """A command far beyond what the motors can follow in one step: every physics step's motor torque stays
    within ±τ_max, and the step says it saturated. From rest the servo asks kv_i·q̇_cmd,i + g_i(q): a command of
    2·τ_max,i/kv_i + |g_i|/kv_i, with kv_i = M_ii/τ at home, asks more than τ_max on every joint, whatever the
    arm (5·q̇_max is not enough for the xArm 7's light wrist)."""
    arm, kin = pair
    arm.set_q(kin.q_home)
    kv = np.diag(arm.joint_inertia()) / arm.servo_time_constant_s
    demand = (2.0 * kin.tau_max + np.abs(kin.gravity_torque(kin.q_home))) / kv
    qdot_cmd = np.maximum(5.0 * kin.qdot_max, demand) * np.where(np.arange(arm.n) % 2 == 0, 1.0, -1.0)
    saturated = np.zeros(arm.n, dtype=bool)
    for _ in range(20):  # one physics step per call, so each step's forces can be read
        result = arm.step_dynamic(qdot_cmd, arm.physics_dt_s, kin.gravity_torque)
        assert np.all(np.abs(arm.data.actuator_force) <= kin.tau_max)
        assert np.all(np.abs(arm.data.qfrc_actuator) <= kin.tau_max + 1e-9)
        saturated |= result.torque_saturated
    assert saturated.all()
    assert result.peak_torque_demand_ratio > 1.0
    arm.set_q(kin.q_home)


def test_a_gentle_command_does_not_saturate(pair) -> None:
    arm, kin = pair
    arm.set_q(kin.q_home)
    result = arm.step_dynamic(np.zeros(arm.n), 0.04, kin.gravity_torque)
    assert not result.torque_saturated.any() and result.peak_torque_demand_ratio < 1.0


def test_pinocchio_gravity_equals_mujoco_bias_at_rest(pair) -> None:
    """The feed-forward model and the simulated arm agree: g(q) (Pinocchio RNEA) = MuJoCo's bias force at
    q̇ = 0, over random configurations (the masses of the welded gripper included)."""
    arm, kin = pair
    rng = np.random.default_rng(3)
    for _ in range(30):
        q = kin.random_configuration(rng)
        arm.set_q(q)
        np.testing.assert_allclose(kin.gravity_torque(q), arm.data.qfrc_bias, atol=1e-8)
    arm.set_q(kin.q_home)


def _robot_com_height_m(arm: MujocoArm) -> float:
    """Height of the centre of mass of the whole arm (the subtree of the first joint's parent body)."""
    root = int(arm.model.body_parentid[arm.model.jnt_bodyid[0]])
    assert arm.model.body(root).name.startswith(ROBOT_PREFIX)
    return float(arm.data.subtree_com[root][2])


def test_gravity_compensation_holds_home_and_without_it_the_arm_sags(pair) -> None:
    arm, kin = pair
    arm.set_q(kin.q_home)
    for _ in range(25):  # 1 s of zero velocity command
        held = arm.step_dynamic(np.zeros(arm.n), 0.04, kin.gravity_torque)
    assert np.max(np.abs(held.q - kin.q_home)) < 1e-6 and np.max(np.abs(held.qdot)) < 1e-6

    arm.set_q(kin.q_home)
    com_home_m = _robot_com_height_m(arm)
    for _ in range(25):
        sagged = arm.step_dynamic(np.zeros(arm.n), 0.04)
    mujoco.mj_forward(arm.model, arm.data)
    # The servos only resist through their velocity error (kv·q̇ = g): the arm keeps falling.
    assert np.max(np.abs(sagged.q - kin.q_home)) > 0.02
    assert _robot_com_height_m(arm) < com_home_m - 1e-3
    arm.set_q(kin.q_home)


def test_home_has_no_contact_and_a_link_in_the_floor_has_one(pair) -> None:
    arm, kin = pair
    arm.set_q(kin.q_home)
    assert arm.contacts() == []
    # A configuration whose flange Pinocchio puts 5 cm or more under the floor (z = 0): MuJoCo must see it.
    rng = np.random.default_rng(11)
    while True:
        q = kin.random_configuration(rng)
        if kin.flange_pose(q)[2, 3] < -0.05:
            break
    arm.set_q(q)
    assert any("world" in pair_ for pair_ in arm.contacts())
    arm.set_q(kin.q_home)


def test_adjacent_links_are_filtered_out(pair) -> None:
    """URDF collision meshes overlap at every joint: the parent filter is what keeps home contact-free."""
    arm, kin = pair
    flags = arm.model.opt.disableflags
    try:
        arm.model.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
        arm.set_q(kin.q_home)
        assert arm.contacts(), "without the filter, adjacent links touch"
    finally:
        arm.model.opt.disableflags = flags
    arm.set_q(kin.q_home)
    assert arm.contacts() == []


def test_servo_contraction_holds_over_the_workspace(pair) -> None:
    """implicitfast integrates the servo's −Kv·q̇ implicitly: one physics step h maps the velocity error by
    (M + h·Kv)⁻¹·M, Kv = diag(M)/τ. Its spectral radius must stay below 1 at every configuration."""
    arm, kin = pair
    assert arm.model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    h, tau = arm.physics_dt_s, arm.servo_time_constant_s
    for q in _free_configurations(arm, kin, 40, seed=5):
        arm.set_q(q)
        M = arm.joint_inertia()
        Kv = np.diag(np.diag(M)) / tau
        rho = np.max(np.abs(np.linalg.eigvals(np.linalg.solve(M + h * Kv, M))))
        assert rho < 1.0
    arm.set_q(kin.q_home)


def test_servos_track_at_random_configurations(pair) -> None:
    """Gains recomputed from M(q). Diagonal servos on a coupled inertia: the velocity error decays as
    exp(−t·M⁻¹Kv), whose slowest mode is τ/λmin(M⁻¹·diag M), not τ. Over random configurations it stays
    below half a control period (measured over 100: 16.5 ms Panda, 11.0 ms UR5, for τ = 5 ms), so a
    velocity step from rest is mostly tracked after one period, and the gains follow the configuration.
    Bound: ½ eᵀMe decays at least at rate 2μ, μ = λmin(M⁻¹Kv) = 1/slowest (d/dt ½ eᵀMe = −eᵀKv e), so
    ‖e(T)‖ ≤ √cond(M) · exp(−μT) · ‖e(0)‖ (worst measured: 9 % of it on the Panda, 7 % UR5, 4 % xArm 7)."""
    arm, kin = pair
    qdot_cmd = 0.03 * kin.qdot_max * np.where(np.arange(arm.n) % 2 == 0, 1.0, -1.0)
    gains = []
    for q in _free_configurations(arm, kin, 15, seed=7):
        arm.set_q(q)
        M = arm.joint_inertia()
        slowest_s = arm.servo_time_constant_s / np.linalg.eigvals(np.linalg.solve(M, np.diag(np.diag(M)))).real.min()
        assert slowest_s < 0.02
        result = arm.step_dynamic(qdot_cmd, 0.04, kin.gravity_torque)
        gains.append(arm.kv.copy())
        # (no saturation check: stretched out, g(q) alone brings the Panda's shoulder near its 87 N·m)
        eig_M = np.linalg.eigvalsh(M)
        bound = np.sqrt(eig_M[-1] / eig_M[0]) * np.exp(-0.04 / slowest_s) * np.linalg.norm(qdot_cmd)
        assert np.linalg.norm(result.qdot - qdot_cmd) < bound
    assert np.ptp(np.array(gains)[:, 0]) > 0  # the first joint's inertia changes with the configuration
    arm.set_q(kin.q_home)


def _dynamic_plant(gravity: bool):
    from vsredund.build import build_loop
    from vsredund.config import load_scenario, scenario_paths

    sc = load_scenario(scenario_paths()["panda-case3e-dynamic"])
    return build_loop(sc.with_(robot={"gravity_compensation": gravity})).plant


def test_logged_twist_is_what_the_camera_did_over_the_period() -> None:
    """The applied twist is the SE(3) log of the camera's displacement over the period, read from MuJoCo's
    own camera site (not from the Pinocchio model the plant uses), over dt; q̇ is the mean joint velocity."""
    plant = _dynamic_plant(gravity=True)
    dt_s = 0.04
    for _ in range(3):
        m = plant.measure()
        q_before, T_before = plant.sim.q, plant.sim.camera_pose()
        qdot = np.linalg.pinv(m.J_cam) @ np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.02])
        applied = plant.apply(qdot, dt_s)
        expected = pin.log6(pin.SE3(inverse(T_before) @ plant.sim.camera_pose())).vector / dt_s
        np.testing.assert_allclose(applied.twist_cam, expected, atol=1e-9)
        np.testing.assert_allclose(applied.qdot, (plant.sim.q - q_before) / dt_s, atol=1e-12)


def test_gravity_compensation_key_reaches_the_plant_and_is_refused_where_it_cannot_act() -> None:
    assert _dynamic_plant(gravity=False).gravity_compensation is False
    assert _dynamic_plant(gravity=True).gravity_compensation is True
    arm = {"name": "x", "plant": "panda", "camera": {"start": [0, 0, 0.6, 0, 0, 0], "goal": [0, 0, 0.3, 0, 0, 0]}}
    assert Scenario.from_mapping({**arm, "robot": {"mode": "dynamic"}}).robot.gravity_compensated
    with pytest.raises(ConfigError, match="gravity_compensation only acts in mode = 'dynamic'"):
        Scenario.from_mapping({**arm, "robot": {"gravity_compensation": True}})
    with pytest.raises(ConfigError, match=r"\[robot\]"):
        Scenario.from_mapping({**arm, "plant": "free-camera", "robot": {"gravity_compensation": False}})
