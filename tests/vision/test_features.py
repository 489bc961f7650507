"""Point features, their interaction matrix and the SE(3) helpers, checked by finite differences."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from vsredund.control.projectors import norm_jacobian
from vsredund.spatial import (
    exp_se3,
    inverse,
    pose_from_vector,
    rotation_from_thetau,
    thetau_from_rotation,
    vector_from_pose,
)
from vsredund.vision.features import (
    DepthMode,
    feature_jacobian,
    interaction_matrix,
    project_points,
    square_corners,
)

vec3 = arrays(np.float64, (3,), elements=st.floats(-1.0, 1.0))


def _pose(t, r_deg):
    return pose_from_vector(np.concatenate([t, r_deg]))


def _moved(T_cam_target, twist, h):
    """Target pose after the camera moved by exp(twist·h) (the free camera's update)."""
    return inverse(exp_se3(twist, h)) @ T_cam_target


@settings(max_examples=60, deadline=None)
@given(vec3, vec3, arrays(np.float64, (6,), elements=st.floats(-1.0, 1.0)))
def test_interaction_matrix_matches_finite_differences(t, r, twist):
    T = _pose(np.array([0.2 * t[0], 0.2 * t[1], 0.8 + 0.3 * t[2]]), 20.0 * r)
    corners = square_corners(0.2)
    s, Z = project_points(T, corners)
    h = 1e-6
    s_plus, _ = project_points(_moved(T, twist, h), corners)
    s_minus, _ = project_points(_moved(T, twist, -h), corners)
    np.testing.assert_allclose((s_plus - s_minus) / (2 * h), interaction_matrix(s, Z) @ twist, atol=1e-6)


@settings(max_examples=40, deadline=None)
@given(vec3, vec3, arrays(np.float64, (6,), elements=st.floats(-1.0, 1.0)))
def test_norm_jacobian_matches_finite_differences(t, r, twist):
    corners = square_corners(0.2)
    s_star, _ = project_points(_pose(np.array([0, 0, 0.5]), np.zeros(3)), corners)
    T = _pose(np.array([0.2 * t[0], 0.2 * t[1], 0.9 + 0.3 * t[2]]), 20.0 * r)
    s, Z = project_points(T, corners)
    e = s - s_star
    h = 1e-6

    def norm_at(step):
        return np.linalg.norm(project_points(_moved(T, twist, step), corners)[0] - s_star)

    fd = (norm_at(h) - norm_at(-h)) / (2 * h)
    np.testing.assert_allclose(fd, norm_jacobian(e, interaction_matrix(s, Z)) @ twist, atol=1e-6)


def test_depth_modes_follow_vpservo():
    corners = square_corners(0.2)
    s, Z = project_points(_pose(np.array([-0.1, 0.1, 1.0]), np.zeros(3)), corners)
    s_star, Z_star = project_points(_pose(np.array([0, 0, 0.5]), np.zeros(3)), corners)
    L_star = interaction_matrix(s_star, Z_star)
    L = interaction_matrix(s, Z)
    assert feature_jacobian(DepthMode.DESIRED, s, Z, L_star) is L_star
    np.testing.assert_array_equal(feature_jacobian(DepthMode.CURRENT, s, Z, L_star), L)
    np.testing.assert_allclose(feature_jacobian(DepthMode.MEAN, s, Z, L_star), 0.5 * (L + L_star))


def test_paper_initial_error_norm_is_0_4():
    corners = square_corners(0.2)
    s, _ = project_points(_pose(np.array([-0.1, 0.1, 1.0]), np.zeros(3)), corners)
    s_star, _ = project_points(_pose(np.array([0, 0, 0.5]), np.zeros(3)), corners)
    assert np.linalg.norm(s - s_star) == pytest.approx(0.4, abs=1e-15)


def test_point_behind_camera_raises():
    with pytest.raises(ValueError, match="behind"):
        project_points(_pose(np.array([0, 0, -0.5]), np.zeros(3)), square_corners(0.2))


@pytest.mark.parametrize("entry", [(0, 3), (1, 3), (2, 3), (0, 0), (1, 1), (2, 2)])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_pose_raises(entry, bad):
    # one non-finite entry of R or t makes some camera coordinate of some corner non-finite (or NaN through
    # inf·0): no feature may come out of it, whichever axis it is on
    T = _pose(np.array([0.0, 0.0, 0.5]), np.zeros(3))
    T[entry] = bad
    with pytest.raises(ValueError, match="depths"):
        project_points(T, square_corners(0.2))


@settings(max_examples=200, deadline=None)
@given(arrays(np.float64, (3,), elements=st.floats(-3.0, 3.0)))
def test_thetau_round_trip(thetau):
    theta = np.linalg.norm(thetau)
    if theta > np.pi - 1e-3:
        thetau = thetau / theta * (np.pi - 1e-3)
    R = rotation_from_thetau(thetau)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(thetau_from_rotation(R), thetau, atol=1e-8)


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, (6,), elements=st.floats(-2.0, 2.0)), st.floats(0.01, 0.5), st.floats(0.01, 0.5))
def test_exp_map_is_a_one_parameter_group(twist, a, b):
    np.testing.assert_allclose(exp_se3(twist, a) @ exp_se3(twist, b), exp_se3(twist, a + b), atol=1e-12)


def test_exp_map_derivative_is_the_twist():
    twist = np.array([0.1, -0.2, 0.3, 0.4, -0.5, 0.6])
    h = 1e-7
    D = (exp_se3(twist, h) - exp_se3(twist, -h)) / (2 * h)
    w = twist[3:]
    expected = np.zeros((4, 4))
    expected[:3, :3] = [[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]
    expected[:3, 3] = twist[:3]
    np.testing.assert_allclose(D, expected, atol=1e-8)


def test_pose_vector_round_trip():
    p = np.array([0.1, -0.2, 0.7, 10.0, -20.0, 30.0])
    np.testing.assert_allclose(vector_from_pose(pose_from_vector(p)), p, atol=1e-12)
