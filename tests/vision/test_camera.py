"""Pinhole camera conventions: intrinsics, pixel ↔ normalised round trips, the MuJoCo frame flip, and the
square-pose estimate from corners."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsredund.spatial import pose_matrix, rotation_from_thetau
from vsredund.vision.camera import (
    R_MJCAM_VISION,
    T_MJCAM_VISION,
    PinholeCamera,
    T_world_visioncam_from_mujoco,
)
from vsredund.vision.features import square_corners
from vsredund.vision.pose import estimate_square_pose
from vsredund.vision.synthetic import fill_convex_polygon, project_square

SIDE_M = 0.1

cameras = st.builds(
    PinholeCamera,
    width_px=st.integers(16, 2000),
    height_px=st.integers(16, 2000),
    fovy_deg=st.floats(10.0, 150.0),
)
normalized_points = st.lists(st.tuples(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0)), min_size=1, max_size=8).map(
    np.array
)


def test_intrinsics_follow_mujoco_fovy_and_pixel_centres():
    cam = PinholeCamera(640, 480, 45.0)
    f = 240.0 / math.tan(math.radians(22.5))
    np.testing.assert_allclose(cam.K, [[f, 0.0, 319.5], [0.0, f, 239.5], [0.0, 0.0, 1.0]])
    # The top edge of the image (v = −½ in the pixel-centre convention) is at fovy/2 above the axis.
    top_edge_xy = cam.normalized_from_pixels([cam.cx_px, -0.5])
    np.testing.assert_allclose(math.degrees(math.atan(-top_edge_xy[0, 1])), 22.5)


def test_explicit_principal_point_is_kept():
    cam = PinholeCamera(100, 80, 60.0, cx_px=40.0, cy_px=30.0)
    np.testing.assert_allclose(cam.pixels_from_normalized([0.0, 0.0]), [[40.0, 30.0]])


@pytest.mark.parametrize(
    "kwargs",
    [
        {"width_px": 0, "height_px": 10, "fovy_deg": 45.0},
        {"width_px": 10.5, "height_px": 10, "fovy_deg": 45.0},
        {"width_px": 10, "height_px": -1, "fovy_deg": 45.0},
        {"width_px": 10, "height_px": 10, "fovy_deg": 0.0},
        {"width_px": 10, "height_px": 10, "fovy_deg": 180.0},
        {"width_px": 10, "height_px": 10, "fovy_deg": float("nan")},
        {"width_px": 10, "height_px": 10, "fovy_deg": "45"},
        {"width_px": 10, "height_px": 10, "fovy_deg": 45.0, "cx_px": float("inf")},
    ],
)
def test_invalid_camera_is_rejected_with_value_error(kwargs):
    with pytest.raises(ValueError):
        PinholeCamera(**kwargs)


def test_points_behind_the_camera_and_bad_shapes_are_rejected():
    cam = PinholeCamera(64, 48, 60.0)
    with pytest.raises(ValueError, match="in front"):
        cam.project([[0.0, 0.0, -1.0]])
    with pytest.raises(ValueError, match="shape"):
        cam.pixels_from_normalized(np.zeros((3, 3)))


@settings(max_examples=60, deadline=None)
@given(cam=cameras, xy=normalized_points)
def test_pixel_normalized_round_trip(cam, xy):
    np.testing.assert_allclose(cam.normalized_from_pixels(cam.pixels_from_normalized(xy)), xy, atol=1e-12)


@settings(max_examples=60, deadline=None)
@given(cam=cameras, xy=normalized_points, depth_m=st.floats(0.05, 20.0))
def test_project_is_k_times_normalized(cam, xy, depth_m):
    P_cam = np.column_stack([xy * depth_m, np.full(len(xy), depth_m)])
    homogeneous = (cam.K @ (P_cam / depth_m).T).T
    np.testing.assert_allclose(cam.project(P_cam), homogeneous[:, :2], rtol=1e-12, atol=1e-9)


def test_rasterised_pixels_agree_with_the_pixel_centre_convention():
    # A square from (10.2, 10.2) to (20.7, 20.7): pixel centres 11…20 are inside, as an OpenGL rasteriser
    # (pixel filled iff its centre, at (j + ½, i + ½) with the edge at 0, is covered) would fill them.
    image = np.full((32, 32), 255, dtype=np.uint8)
    fill_convex_polygon(image, [[10.2, 10.2], [20.7, 10.2], [20.7, 20.7], [10.2, 20.7]], 0)
    rows, cols = np.nonzero(image == 0)
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (11, 20, 11, 20)


def test_mujoco_camera_flip():
    np.testing.assert_allclose(R_MJCAM_VISION @ R_MJCAM_VISION, np.eye(3))
    np.testing.assert_allclose(T_MJCAM_VISION[:3, :3], R_MJCAM_VISION)
    # A MuJoCo camera at the origin with identity orientation looks down world −z, with y up.
    T_world_cam = T_world_visioncam_from_mujoco(np.zeros(3), np.eye(3).ravel())
    np.testing.assert_allclose(T_world_cam[:3, 2], [0.0, 0.0, -1.0])  # optical axis
    np.testing.assert_allclose(T_world_cam[:3, 1], [0.0, -1.0, 0.0])  # image down = world down
    cam = PinholeCamera(64, 48, 60.0)
    P_world = np.array([[0.0, 0.1, -1.0], [0.1, 0.0, -1.0]])  # above and right of the optical axis
    T_cam_world = np.linalg.inv(T_world_cam)
    uv = cam.project(P_world @ T_cam_world[:3, :3].T + T_cam_world[:3, 3])
    assert uv[0, 1] < cam.cy_px  # above → higher in the image (smaller v)
    assert uv[1, 0] > cam.cx_px  # right → larger u


def test_mujoco_pose_helper_validates_its_inputs():
    with pytest.raises(ValueError, match="cam_xpos"):
        T_world_visioncam_from_mujoco(np.zeros(2), np.eye(3))
    with pytest.raises(ValueError, match="rotation"):
        T_world_visioncam_from_mujoco(np.zeros(3), 2.0 * np.eye(3))
    T = T_world_visioncam_from_mujoco([1.0, 2.0, 3.0], np.eye(3))
    np.testing.assert_allclose(T[:3, 3], [1.0, 2.0, 3.0])


def _pose(thetau_deg, t_m):
    return pose_matrix(rotation_from_thetau(np.deg2rad(thetau_deg)), np.asarray(t_m, dtype=float))


@pytest.mark.parametrize(
    ("thetau_deg", "t_m"),
    [([0, 0, 0], [0, 0, 0.5]), ([20, -15, 70], [0.05, -0.03, 0.6]), ([-35, 10, -160], [-0.04, 0.02, 0.4])],
)
def test_square_pose_from_exact_corners(thetau_deg, t_m):
    cam = PinholeCamera(640, 480, 60.0)
    T_cam_target = _pose(thetau_deg, t_m)
    pose = estimate_square_pose(project_square(cam, T_cam_target, SIDE_M), SIDE_M, cam)
    np.testing.assert_allclose(pose.T_cam_target[:3, :3], T_cam_target[:3, :3], atol=1e-6)
    np.testing.assert_allclose(pose.T_cam_target[:3, 3], T_cam_target[:3, 3], rtol=1e-6, atol=1e-9)
    P_cam = square_corners(SIDE_M) @ T_cam_target[:3, :3].T + T_cam_target[:3, 3]
    np.testing.assert_allclose(pose.corner_depths_m, P_cam[:, 2], rtol=1e-6)
    assert pose.reprojection_rms_px < 1e-6


def test_square_pose_keeps_the_ippe_branch_nearest_the_previous_pose():
    # A small, distant, slightly tilted square: the two IPPE poses (tilted one way or the other) reproject
    # within a fraction of a pixel, so only continuity can choose.
    cam = PinholeCamera(320, 240, 60.0)
    T_true = _pose([8, 0, 0], [0.0, 0.0, 3.0])
    T_mirror = _pose([-8, 0, 0], [0.0, 0.0, 3.0])
    corners_px = project_square(cam, T_true, SIDE_M)
    near_true = estimate_square_pose(corners_px, SIDE_M, cam, T_cam_target_prev=T_true)
    near_mirror = estimate_square_pose(corners_px, SIDE_M, cam, T_cam_target_prev=T_mirror)
    np.testing.assert_allclose(near_true.T_cam_target[:3, :3], T_true[:3, :3], atol=1e-6)
    tilt_deg = np.rad2deg(np.arcsin(near_mirror.T_cam_target[2, 1]))
    assert tilt_deg < -4.0  # the mirrored branch, tilted the other way like T_mirror
    assert near_mirror.reprojection_rms_px < 0.5


def test_square_pose_rejects_bad_corners():
    cam = PinholeCamera(64, 48, 60.0)
    with pytest.raises(ValueError):
        estimate_square_pose(np.full((4, 2), np.nan), SIDE_M, cam)
    with pytest.raises(ValueError):
        estimate_square_pose(np.zeros((3, 2)), SIDE_M, cam)
    with pytest.raises(ValueError):
        estimate_square_pose(np.zeros((4, 2)), -1.0, cam)


@pytest.mark.render
def test_synthetic_renderer_matches_mujoco_pixel_for_pixel():
    """The whole convention at once: MuJoCo's fovy, the vision/MuJoCo camera flip and the pixel-centre
    principal point make the analytic square, rasterised by :mod:`vsredund.vision.synthetic`, identical to
    MuJoCo's own non-antialiased render of it."""
    import mujoco  # a hard dependency: imported here only to keep this module light

    scene = """<mujoco><visual><quality offsamples="0"/>
      <headlight ambient="1 1 1" diffuse="0 0 0" specular="0 0 0"/></visual>
      <worldbody>
        <geom type="box" size="5 5 0.001" pos="0 0 -0.01" rgba="1 1 1 1"/>
        <geom name="target" type="box" size="0.05 0.05 1e-6" euler="0 0 0.4" pos="0.01 -0.02 0" rgba="0 0 0 1"/>
        <camera name="eye" pos="0.05 -0.3 0.5" xyaxes="1 0 0 0 0.85 0.5" fovy="50"/>
      </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(scene)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    renderer = mujoco.Renderer(model, height=240, width=320)
    renderer.update_scene(data, camera="eye")
    rendered_dark = renderer.render()[:, :, 0] < 128
    renderer.close()

    cam = PinholeCamera(320, 240, float(model.cam_fovy[0]))
    T_cam_world = np.linalg.inv(T_world_visioncam_from_mujoco(data.cam_xpos[0], data.cam_xmat[0]))
    target = model.geom("target").id
    T_world_target = pose_matrix(data.geom_xmat[target].reshape(3, 3), data.geom_xpos[target])
    expected = np.full((240, 320), 255, dtype=np.uint8)
    fill_convex_polygon(expected, project_square(cam, T_cam_world @ T_world_target, SIDE_M), 0)
    assert rendered_dark.sum() > 1000
    np.testing.assert_array_equal(rendered_dark, expected < 128)
