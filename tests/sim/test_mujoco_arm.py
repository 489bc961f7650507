"""MuJoCo plant vs Pinocchio truth: same camera pose, Jacobian = MuJoCo's finite differences, images in the
vision convention, velocity servos that track, and no MuJoCo warning."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from vsredund.robot import ArmKinematics, load_description
from vsredund.sim.mujoco import MujocoArm, render_views
from vsredund.spatial import inverse, pose_from_vector, thetau_from_rotation

ROBOTS = ("panda", "ur5")
FOVY_DEG, WIDTH, HEIGHT = 60.0, 320, 240


@pytest.fixture(scope="module", params=ROBOTS)
def pair(request: pytest.FixtureRequest):
    arm = MujocoArm(request.param)
    yield arm, ArmKinematics(arm.description)
    arm.close()


def _pose_error(T_a: np.ndarray, T_b: np.ndarray) -> tuple[float, float]:
    """(translation [m], rotation angle [rad]) between two poses."""
    return (
        float(np.linalg.norm(T_a[:3, 3] - T_b[:3, 3])),
        float(np.linalg.norm(thetau_from_rotation(T_a[:3, :3].T @ T_b[:3, :3]))),
    )


def test_joint_order_and_count_match_pinocchio(pair) -> None:
    arm, kin = pair
    assert arm.n == kin.n and arm.joint_names == kin.joint_names


def test_camera_pose_agrees_with_pinocchio_over_random_configurations(pair) -> None:
    arm, kin = pair
    rng = np.random.default_rng(0)
    worst_m, worst_rad = 0.0, 0.0
    for _ in range(150):
        q = kin.random_configuration(rng)
        arm.set_q(q)
        err_m, err_rad = _pose_error(arm.camera_pose(), kin.camera_pose(q))
        worst_m, worst_rad = max(worst_m, err_m), max(worst_rad, err_rad)
    assert worst_m < 1e-9 and worst_rad < 1e-9
    arm.set_q(kin.q_home)


def test_a_rotated_mount_agrees_too() -> None:
    """Identity mount rotations would hide a quaternion-convention slip; a skewed mount does not."""
    desc = replace(
        load_description("panda"),
        T_flange_cam=pose_from_vector(np.array([0.05, -0.03, 0.08, 25.0, -40.0, 70.0])),
    )
    arm, kin = MujocoArm(desc), ArmKinematics(desc)
    rng = np.random.default_rng(5)
    for _ in range(20):
        q = kin.random_configuration(rng)
        arm.set_q(q)
        err_m, err_rad = _pose_error(arm.camera_pose(), kin.camera_pose(q))
        assert err_m < 1e-9 and err_rad < 1e-9


def test_rendering_camera_is_the_vision_frame_turned_by_pi_about_x(pair) -> None:
    arm, kin = pair
    arm.set_q(kin.q_home)
    np.testing.assert_allclose(arm.mujoco_camera_pose(), arm.camera_pose() @ np.diag([1, -1, -1, 1]), atol=1e-12)


def test_camera_jacobian_matches_mujoco_finite_differences(pair) -> None:
    """Column i of J_cam (Pinocchio, LOCAL, (v, ω)) = body twist of MuJoCo's camera per unit q̇_i:
    central differences of T_cam(q)⁻¹·T_cam(q ± h e_i) through the SE(3) log map."""
    arm, kin = pair
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(5):
        q = kin.random_configuration(rng)
        arm.set_q(q)
        T0_inv = inverse(arm.camera_pose())
        J_fd = np.zeros((6, kin.n))
        for i in range(kin.n):
            dq = np.zeros(kin.n)
            dq[i] = h
            arm.set_q(q + dq)
            twist_plus = pin.log6(pin.SE3(T0_inv @ arm.camera_pose())).vector
            arm.set_q(q - dq)
            twist_minus = pin.log6(pin.SE3(T0_inv @ arm.camera_pose())).vector
            J_fd[:, i] = (twist_plus - twist_minus) / (2 * h)
        np.testing.assert_allclose(kin.camera_jacobian(q), J_fd, atol=1e-6)
    arm.set_q(kin.q_home)


def _dark_box(image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the dark pixels: the black square."""
    return np.nonzero(image.mean(axis=2) < 60)


def _board_under_camera(arm) -> np.ndarray:
    """A face-up board on the floor right under the camera (which looks straight down at home): the image
    tests below want the square centred, wherever the model's default target is."""
    T_world_target = np.eye(4)
    T_world_target[:2, 3] = arm.camera_pose()[:2, 3]
    T_world_target[2, 3] = 0.001
    return T_world_target


def test_wrist_image_at_home_shows_the_square_where_the_pinhole_model_puts_it(pair) -> None:
    arm, kin = pair
    arm.set_q(kin.q_home)
    arm.set_target(_board_under_camera(arm), 0.2)
    image = arm.render_wrist(FOVY_DEG, WIDTH, HEIGHT)
    assert image.shape == (HEIGHT, WIDTH, 3) and image.dtype == np.uint8
    rows, cols = _dark_box(image)
    assert image[HEIGHT // 2, WIDTH // 2].max() < 30  # black in the middle
    # Corners projected with f = (H/2)/tan(fovy/2), principal point ((W-1)/2, (H-1)/2), pixel-centre coords.
    f_px = (HEIGHT / 2) / np.tan(np.deg2rad(FOVY_DEG) / 2)
    half = 0.1
    corners = np.array([[-half, -half, 0, 1], [half, -half, 0, 1], [half, half, 0, 1], [-half, half, 0, 1]])
    P = (arm.T_cam_target() @ corners.T)[:3]
    u = f_px * P[0] / P[2] + (WIDTH - 1) / 2
    v = f_px * P[1] / P[2] + (HEIGHT - 1) / 2
    # A pixel is drawn iff its centre is covered: the first dark pixel is within one pixel inside the edge.
    assert -0.05 < cols.min() - u.min() < 1.05 and -1.05 < cols.max() - u.max() < 0.05
    assert -0.05 < rows.min() - v.min() < 1.05 and -1.05 < rows.max() - v.max() < 0.05
    # The white board around it.
    assert image[rows.min() - 5, (cols.min() + cols.max()) // 2].min() > 150


def test_image_axes_follow_the_vision_convention(pair) -> None:
    """Target moved along the camera's +x goes right (columns grow); along +y goes down (rows grow)."""
    arm, kin = pair
    arm.set_q(kin.q_home)
    T_world_cam = arm.camera_pose()
    T0 = _board_under_camera(arm)
    centroids = {}
    for axis in (0, 1):
        T = T0.copy()
        T[:3, 3] += 0.05 * T_world_cam[:3, axis]
        arm.set_target(T, 0.1)
        rows, cols = _dark_box(arm.render_wrist(FOVY_DEG, WIDTH, HEIGHT))
        centroids[axis] = (rows.mean(), cols.mean())
    arm.set_target(T0, 0.1)
    rows0, cols0 = _dark_box(arm.render_wrist(FOVY_DEG, WIDTH, HEIGHT))
    assert centroids[0][1] > cols0.mean() + 10 and abs(centroids[0][0] - rows0.mean()) < 1
    assert centroids[1][0] > rows0.mean() + 10 and abs(centroids[1][1] - cols0.mean()) < 1
    arm.set_target(T0, arm.description.target_side_m)


def test_outside_view_renders(pair) -> None:
    arm, kin = pair
    arm.set_q(kin.q_home)
    image = arm.render_outside(WIDTH, HEIGHT)
    assert image.shape == (HEIGHT, WIDTH, 3) and image.dtype == np.uint8
    assert image.std() > 10  # not a blank frame
    assert (image.mean(axis=2) < 40).any() and (image.min(axis=2) > 200).any()  # the board is in view


def test_dynamic_step_tracks_a_constant_joint_velocity_without_warnings(pair) -> None:
    arm, kin = pair
    arm.set_q(kin.q_home)
    arm.clear_warnings()
    qdot_cmd = np.linspace(-0.2, 0.2, arm.n)
    q0, dt_s, n_periods = arm.q, 0.04, 12
    for _ in range(n_periods):
        result = arm.step_dynamic(qdot_cmd, dt_s, kin.gravity_torque)
    assert np.max(np.abs(result.qdot - qdot_cmd)) < 0.01 * np.max(np.abs(qdot_cmd))
    # A few servo time constants of lag at the start, nothing more.
    assert np.max(np.abs(result.q - (q0 + qdot_cmd * dt_s * n_periods))) < 5e-3
    assert arm.warning_counts() == {}
    arm.set_q(kin.q_home)


def test_warnings_are_detected(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)  # MuJoCo appends the warning to ./MUJOCO_LOG.TXT: keep it out of the repo
    arm = MujocoArm("ur5")
    arm.data.qvel[0] = np.nan  # MuJoCo detects the bad velocity, warns and resets
    arm.step_dynamic(np.zeros(arm.n), 0.002)
    assert "mjWARN_BADQVEL" in arm.warning_counts()
    arm.clear_warnings()
    assert arm.warning_counts() == {}


def test_step_period_must_be_a_multiple_of_the_physics_step() -> None:
    arm = MujocoArm("ur5")
    with pytest.raises(ValueError, match="multiple"):
        arm.step_dynamic(np.zeros(arm.n), 0.0015)


def test_offscreen_samples_is_a_constructor_argument() -> None:
    """None keeps scene.xml's multisampling; a value replaces it before any GL context exists."""
    desc = load_description("ur5")
    scene_samples = mujoco.MjModel.from_xml_path(str(desc.scene_path)).vis.quality.offsamples
    assert MujocoArm(desc).model.vis.quality.offsamples == scene_samples
    assert MujocoArm(desc, offscreen_samples=scene_samples + 3).model.vis.quality.offsamples == scene_samples + 3
    with pytest.raises(ValueError, match="offscreen_samples"):
        MujocoArm(desc, offscreen_samples=-1)


def test_render_views_writes_two_pngs(tmp_path: Path) -> None:
    paths = render_views("ur5", None, None, None, FOVY_DEG, WIDTH, HEIGHT, tmp_path / "views")
    assert [p.name for p in paths] == ["ur5_wrist.png", "ur5_outside.png"]
    assert all(p.is_file() and p.stat().st_size > 1000 for p in paths)
