"""SceneCollisions (sim/mujoco/collisions.py): the arm against the floor, the target board and itself, with
expectations from Pinocchio's kinematics or from MuJoCo's distance query, not from the check itself."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vsredund.robot.kinematics import ArmKinematics
from vsredund.sim.mujoco import ROBOT_PREFIX, MujocoArm
from vsredund.sim.mujoco.collisions import FLOOR_GEOM, SceneCollisions
from vsredund.spatial import pose_matrix

ROBOTS = {"panda": "panda_link0", "ur5": "base_link"}


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def arm(request):
    kin = ArmKinematics(request.param)
    sim = MujocoArm(request.param)
    sim.set_target(kin.description.T_world_target, 0.2)
    yield kin, sim, SceneCollisions(sim)
    sim.close()


def test_the_base_rests_on_the_floor_yet_home_is_clear(arm):
    """Without the base's exclusion every run would stop: MuJoCo measures the base touching the floor."""
    kin, sim, check = arm
    m = sim.model
    floor = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, FLOOR_GEOM)
    base = ROBOT_PREFIX + ROBOTS[kin.description.name]
    base_geoms = [g for g in range(m.ngeom) if m.body(int(m.geom_bodyid[g])).name == base]
    sim.set_q(kin.q_home)
    gap_m = min(mujoco.mj_geomDistance(m, sim.data, g, floor, 1.0, None) for g in base_geoms)
    assert gap_m <= 1e-3
    assert check.first_contact(kin.q_home) is None


def test_a_camera_well_below_the_floor_is_reported(arm):
    """Random configurations: wherever Pinocchio puts the camera more than 2 cm under z = 0, the check stops."""
    kin, _, check = arm
    rng = np.random.default_rng(3)
    below = 0
    for _ in range(300):
        q = rng.uniform(kin.q_min, kin.q_max)
        if kin.camera_pose(q)[2, 3] < -0.02:
            below += 1
            assert check.first_contact(q) is not None, q
    assert below >= 10  # the sample does reach under the floor


def test_a_board_through_the_camera_is_reported_and_the_query_leaves_the_simulator_alone(arm):
    kin, sim, check = arm
    T_world_cam = kin.camera_pose(kin.q_home)
    sim.set_q(kin.q_home)
    qpos = sim.data.qpos.copy()
    # the board's plane 1 cm behind the optical centre, across the camera housing
    T_world_board = pose_matrix(T_world_cam[:3, :3], T_world_cam[:3, 3] - 0.01 * T_world_cam[:3, 2])
    sim.set_target(T_world_board, 0.2)
    try:
        contact = check.first_contact(kin.q_home)
    finally:
        sim.set_target(kin.description.T_world_target, 0.2)
    assert contact is not None and "hits the target board" in contact
    assert np.array_equal(sim.data.qpos, qpos)
    assert check.first_contact(kin.q_home) is None  # the board back on the floor: clear again
