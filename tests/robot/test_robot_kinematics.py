"""The arms' kinematic truth (Pinocchio): model loading, the camera Jacobian's rank facts, IK, clear errors.

The MuJoCo-vs-Pinocchio agreement and the finite-difference Jacobian check live in tests/sim/test_mujoco_arm.py.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from vsredund.errors import ModelError, UnreachableError, VsredundError
from vsredund.robot import ArmKinematics, available_robots, load_description
from vsredund.spatial import exp_se3, inverse, pose_from_vector, thetau_from_rotation

ROBOTS = {"panda": 7, "ur5": 6}


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def kin(request: pytest.FixtureRequest) -> ArmKinematics:
    return ArmKinematics(request.param)


def interaction_matrix(points_cam: np.ndarray) -> np.ndarray:
    """The 2N×6 interaction matrix of N image points (x, y, Z) in the camera frame (standard formula)."""
    rows = []
    for X, Y, Z in points_cam:
        x, y = X / Z, Y / Z
        rows.append([-1 / Z, 0, x / Z, x * y, -(1 + x * x), y])
        rows.append([0, -1 / Z, y / Z, 1 + y * y, -x * y, -x])
    return np.array(rows)


def square_in_camera(kin: ArmKinematics, q: np.ndarray) -> np.ndarray:
    """The default target's 4 corners expressed in the camera frame at q."""
    desc = kin.description
    half = desc.target_side_m / 2
    corners = np.array([[-half, -half, 0, 1], [half, -half, 0, 1], [half, half, 0, 1], [-half, half, 0, 1]])
    T_cam_target = inverse(kin.camera_pose(q)) @ desc.T_world_target
    return (T_cam_target @ corners.T).T[:, :3]


def test_both_robots_are_available_with_their_dof() -> None:
    assert set(ROBOTS) <= set(available_robots())
    for name, n in ROBOTS.items():
        kin = ArmKinematics(name)
        assert kin.n == n == len(kin.joint_names)
        assert kin.q_min.shape == kin.q_max.shape == kin.qdot_max.shape == (n,)
        assert np.all(kin.q_min < kin.q_max) and np.all(kin.qdot_max > 0)


def test_camera_frame_is_the_mount_on_the_flange(kin: ArmKinematics) -> None:
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = kin.random_configuration(rng)
        expected = kin.flange_pose(q) @ kin.description.T_flange_cam
        np.testing.assert_allclose(kin.camera_pose(q), expected, atol=1e-12)


def test_home_looks_at_the_default_target(kin: ArmKinematics) -> None:
    """All four corners in front of the camera and inside a 60° field of view at home."""
    P = square_in_camera(kin, kin.q_home)
    assert np.all(P[:, 2] > 0.2)
    assert np.all(np.abs(P[:, :2] / P[:, 2:3]) < np.tan(np.deg2rad(30)))


def test_pose_and_jacobian_in_one_pass_match_the_separate_calls(kin: ArmKinematics) -> None:
    q = kin.random_configuration(np.random.default_rng(2))
    T, J = kin.camera_pose_and_jacobian(q)
    np.testing.assert_allclose(T, kin.camera_pose(q), atol=1e-14)
    np.testing.assert_allclose(J, kin.camera_jacobian(q), atol=1e-14)


def test_camera_jacobian_against_pinocchio_finite_differences(kin: ArmKinematics) -> None:
    """J_cam columns = body twists (v, ω) of the camera per unit joint rate, via the SE(3) log map.

    The MuJoCo-based version of this check is in tests/sim/test_mujoco_arm.py; this one needs no simulator.
    """
    rng = np.random.default_rng(3)
    h = 1e-6
    for _ in range(5):
        q = kin.random_configuration(rng)
        J = kin.camera_jacobian(q)
        T0 = pin.SE3(kin.camera_pose(q))
        for i in range(kin.n):
            dq = np.zeros(kin.n)
            dq[i] = h
            twist_plus = pin.log6(T0.actInv(pin.SE3(kin.camera_pose(q + dq)))).vector
            twist_minus = pin.log6(T0.actInv(pin.SE3(kin.camera_pose(q - dq)))).vector
            np.testing.assert_allclose((twist_plus - twist_minus) / (2 * h), J[:, i], atol=1e-6)


def test_jacobian_predicts_the_motion_of_the_vision_frame(kin: ArmKinematics) -> None:
    """Moving q along q̇ for dt displaces the camera by exp(J q̇ dt) in its own frame (vision axes)."""
    q = kin.q_home
    qdot = np.linspace(-0.3, 0.3, kin.n)
    dt_s = 1e-5
    predicted = kin.camera_pose(q) @ exp_se3(kin.camera_jacobian(q) @ qdot, dt_s)
    np.testing.assert_allclose(kin.camera_pose(q + qdot * dt_s), predicted, atol=1e-9)


@pytest.mark.parametrize(("name", "rank_J", "rank_P"), [("panda", 6, 1), ("ur5", 6, 0)])
def test_rank_of_the_point_task_jacobian(name: str, rank_J: int, rank_P: int) -> None:
    """J_e = L_s · J_cam (4 points, 8×n) has rank 6: one redundant dof left on the Panda, none on the UR5."""
    kin = ArmKinematics(name)
    q = kin.q_home
    J_e = interaction_matrix(square_in_camera(kin, q)) @ kin.camera_jacobian(q)
    assert J_e.shape == (8, kin.n)
    assert np.linalg.matrix_rank(J_e, tol=1e-8) == rank_J
    P = np.eye(kin.n) - np.linalg.pinv(J_e) @ J_e
    assert np.linalg.matrix_rank(P, tol=1e-8) == rank_P


def test_ik_reaches_a_reachable_pose(kin: ArmKinematics) -> None:
    rng = np.random.default_rng(4)
    q_goal = kin.q_home + rng.uniform(-0.3, 0.3, kin.n)
    T_goal = kin.camera_pose(q_goal)
    q = kin.solve_ik(T_goal, kin.q_home)
    assert kin.within_limits(q)
    T = kin.camera_pose(q)
    assert np.linalg.norm(T[:3, 3] - T_goal[:3, 3]) < 1e-8
    assert np.linalg.norm(thetau_from_rotation(T[:3, :3].T @ T_goal[:3, :3])) < 1e-8


def test_ik_raises_unreachable_for_a_pose_out_of_reach(kin: ArmKinematics) -> None:
    T_goal = pose_from_vector(np.array([3.0, 0.0, 0.5, 180.0, 0.0, 0.0]))  # 3 m away: beyond either arm
    with pytest.raises(UnreachableError, match="joint limits"):
        kin.solve_ik(T_goal, kin.q_home, restarts=2)


def test_unknown_robot_names_the_choices() -> None:
    with pytest.raises(ModelError, match=r"available: .*panda"):
        load_description("kuka")


def _write_variant(tmp_path: Path, old: str, new: str) -> Path:
    src = load_description("panda").source
    text = src.read_text()
    assert old in text
    path = tmp_path / "robot.toml"
    path.write_text(text.replace(old, new))
    (tmp_path / "scene.xml").write_text((src.parent / "scene.xml").read_text())
    return path


@pytest.mark.parametrize(
    ("old", "new", "key"),
    [
        ("translation_m = [0.06, 0.0, 0.075]", "translation_m = [0.06, 0.0]", "camera_mount.translation_m"),
        ('flange_frame = "panda_hand"', 'flange_frame = "panda_wrist"', "flange_frame"),
        ("panda_finger_joint2 = 0.0", "panda_finger_joint3 = 0.0", "locked_joints.panda_finger_joint3"),
        ("side_m = 0.2", "side_m = -0.2", "target.side_m"),
        ("q_rad = [0.0, ", "q_rad = [", "home.q_rad"),
        ('urdf = "robots/', 'urdf = "robotz/', "urdf"),
    ],
)
def test_model_errors_name_the_file_and_the_key(tmp_path: Path, old: str, new: str, key: str) -> None:
    path = _write_variant(tmp_path, old, new)
    with pytest.raises(ModelError) as info:
        ArmKinematics(load_description(path))
    assert str(path) in str(info.value) and f"'{key}'" in str(info.value)
    assert isinstance(info.value, VsredundError)


def test_a_rotated_mount_is_honoured() -> None:
    """A non-trivial T_flange_cam (not identity rotation) goes through unchanged (guards conventions)."""
    desc = load_description("ur5")
    T_mount = pose_from_vector(np.array([0.03, -0.02, 0.05, 10.0, -20.0, 30.0]))
    kin = ArmKinematics(replace(desc, T_flange_cam=T_mount))
    q = kin.q_home
    np.testing.assert_allclose(kin.camera_pose(q), kin.flange_pose(q) @ T_mount, atol=1e-12)
