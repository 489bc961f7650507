"""The distance machinery of obstacle avoidance: MuJoCo's mj_geomDistance pairs (sim/mujoco/distances.py),
Pinocchio's point Jacobians (ArmKinematics.point_jacobians) against finite differences and MuJoCo's mj_jac,
and the distance Jacobian a = nᵀJ of the arm plant against finite differences of the measured distances."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from vsredund.errors import ServoStop
from vsredund.robot.kinematics import ArmKinematics
from vsredund.sim.arm_plant import AnalyticFeatures, ArmPlant
from vsredund.sim.mujoco import ROBOT_PREFIX, MujocoArm
from vsredund.sim.mujoco.distances import ObstacleDistances
from vsredund.sim.mujoco.scene import ObstacleGeom
from vsredund.spatial import pose_matrix
from vsredund.vision.features import square_corners

ROBOTS = ["panda", "ur5"]


def _sphere(center, radius=0.03, velocity=(0.0, 0.0, 0.0)) -> ObstacleGeom:
    return ObstacleGeom("sphere", (radius,), pose_matrix(np.eye(3), np.asarray(center, float)), velocity)


def _near_q(kin: ArmKinematics, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.clip(kin.q_home + rng.uniform(-0.3, 0.3, kin.n), kin.q_min, kin.q_max)


@pytest.mark.parametrize("robot", ROBOTS)
def test_point_jacobians_match_finite_differences_and_mj_jac(robot: str) -> None:
    kin = ArmKinematics(robot)
    sim = MujocoArm(robot)
    rng = np.random.default_rng(1)
    q = _near_q(kin, 2)
    sim.set_q(q)
    links = ["wrist_3_link", "forearm_link"] if robot == "ur5" else ["panda_link7", "panda_link4"]
    points = []
    for link in links:
        body = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, ROBOT_PREFIX + link)
        points.append(sim.data.xpos[body] + rng.uniform(-0.05, 0.05, 3))  # a point fixed to the link
    points = np.array(points)
    J = kin.point_jacobians(q, links, points)
    h = 1e-6
    for i, link in enumerate(links):
        body = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_BODY, ROBOT_PREFIX + link)
        jacp = np.zeros((3, sim.model.nv))
        mujoco.mj_jac(sim.model, sim.data, jacp, None, points[i], body)
        assert np.allclose(J[i], jacp, atol=1e-9)
        # finite differences of the point carried by the link: p(q) = T_world_link(q) · p_link
        R0, t0 = sim.data.xmat[body].reshape(3, 3).copy(), sim.data.xpos[body].copy()
        p_link = R0.T @ (points[i] - t0)
        fd = np.zeros((3, kin.n))
        for j in range(kin.n):
            cols = []
            for sign in (1.0, -1.0):
                dq = np.zeros(kin.n)
                dq[j] = sign * h
                sim.set_q(q + dq)
                cols.append(sim.data.xmat[body].reshape(3, 3) @ p_link + sim.data.xpos[body])
            fd[:, j] = (cols[0] - cols[1]) / (2 * h)
        sim.set_q(q)
        assert np.allclose(J[i], fd, atol=1e-6)


def _plant(robot: str, obstacles: list[ObstacleGeom]) -> ArmPlant:
    kin = ArmKinematics(robot)
    sim = MujocoArm(robot, obstacles=obstacles)
    corners = square_corners(0.12)
    T_world_target = kin.description.T_world_target
    source = AnalyticFeatures(corners)
    return ArmPlant(kin, kin.q_home, T_world_target, source, corners, sim=sim, obstacles=ObstacleDistances(sim))


def _camera_position(robot: str) -> np.ndarray:
    kin = ArmKinematics(robot)
    return kin.camera_pose(kin.q_home)[:3, 3]


@pytest.mark.parametrize("robot", ROBOTS)
def test_distance_jacobian_matches_finite_differences_of_measured_distances(robot: str) -> None:
    """ḋ = a·q̇ for the pairs near the obstacle (a sphere 6 cm beside the camera): a from the plant's normals
    and Pinocchio's point Jacobians, checked against central differences of mj_geomDistance."""
    center = _camera_position(robot) + np.array([0.0, 0.08, 0.0])
    plant = _plant(robot, [_sphere(center)])
    q = plant.kin.q_home
    prox = plant._proximity(q, 0.0)
    assert prox is not None
    near = np.flatnonzero(prox.distance_m < 0.15)
    assert near.size > 0
    h = 1e-6
    rng = np.random.default_rng(3)
    for _ in range(3):
        dq = rng.normal(size=plant.kin.n)
        dq /= np.linalg.norm(dq)
        d_plus = plant.obstacles.query(q + h * dq, 0.0).distance_m
        d_minus = plant.obstacles.query(q - h * dq, 0.0).distance_m
        fd = (d_plus - d_minus) / (2 * h)
        assert np.allclose(prox.distance_jacobian[near] @ dq, fd[near], atol=2e-4)


def test_moving_obstacle_drift_matches_the_time_derivative_and_distances_are_true() -> None:
    center = _camera_position("ur5") + np.array([0.0, 0.1, 0.0])
    v = (0.0, -0.05, 0.0)  # towards the camera
    plant = _plant("ur5", [_sphere(center, velocity=v)])
    q = plant.kin.q_home
    prox = plant._proximity(q, 0.0)
    near = int(np.argmin(prox.distance_m))
    h = 1e-4
    fd = (plant.obstacles.query(q, h).distance_m - plant.obstacles.query(q, -h).distance_m) / (2 * h)
    assert prox.drift_m_s[near] == pytest.approx(fd[near], abs=1e-6)
    assert prox.drift_m_s[near] < 0.0  # approaching
    # a sphere's distance is |p_robot - c| - r at the robot's nearest point
    pairs = plant.obstacles.query(q, 0.0)
    gap = np.linalg.norm(pairs.point_robot_world[near] - center) - 0.03
    assert pairs.distance_m[near] == pytest.approx(gap, abs=1e-6)


def test_a_command_onto_the_obstacle_is_not_applied_and_the_reason_names_link_and_obstacle() -> None:
    kin = ArmKinematics("ur5")
    T = kin.camera_pose(kin.q_home)
    center = T[:3, 3] + T[:3, 2] * 0.06  # on the optical axis, 6 cm ahead of the camera
    plant = _plant("ur5", [_sphere(center, radius=0.02)])
    m = plant.measure()
    assert m.proximity is not None and float(m.proximity.distance_m.min()) > 0.0
    qdot = np.linalg.pinv(m.J_cam) @ np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0])  # forward at 0.5 m/s
    q_before = plant.q.copy()
    with pytest.raises(ServoStop, match=r"collision: link .* and obstacle #0 touch .*command not applied"):
        for _ in range(20):
            plant.apply(qdot, 0.04)
            plant.measure()
    assert float(plant.report().metrics["min_obstacle_distance"]) > 0.0  # the refused state is not counted
    assert not np.array_equal(plant.q, q_before)
