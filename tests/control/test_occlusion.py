"""Occlusion avoidance (control/occlusion.py): the margins against the projected rim of the disc, their
interaction matrix and drift against finite differences, and the band law in pixels (zero outside the band,
the right sign inside, continuity at the band edges, nothing forced through P = 0)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from vsredund.control.context import ImageMargins
from vsredund.control.occlusion import (
    OcclusionAvoidance,
    occluder_in_view,
    occlusion_image_margins,
    occlusion_margins,
)
from vsredund.control.projectors import DenseProjector
from vsredund.control.secondary import TaskContext
from vsredund.spatial import exp_se3, inverse

F_PX = 200.0
SAFE_PX, CRIT_PX = 40.0, 15.0
seeds = st.integers(min_value=0, max_value=2**32 - 1)


def scene(rng: np.random.Generator) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Four points about 0.5 m ahead and a disc centre between them and the camera (camera frame)."""
    points = np.column_stack([rng.uniform(-0.1, 0.1, 4), rng.uniform(-0.1, 0.1, 4), rng.uniform(0.4, 0.6, 4)])
    center = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), rng.uniform(0.15, 0.3)])
    return points, center, float(rng.uniform(0.005, 0.02))


def features(points: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return (points[:, :2] / points[:, 2:]).reshape(-1), points[:, 2].copy()


def test_margin_is_the_pixel_distance_to_the_projected_rim_of_a_fronto_parallel_disc():
    rng = np.random.default_rng(3)
    points, center, radius = scene(rng)
    angles = np.linspace(0.0, 2 * np.pi, 20000, endpoint=False)
    rim = center + radius * np.column_stack([np.cos(angles), np.sin(angles), np.zeros_like(angles)])
    rim_px = F_PX * rim[:, :2] / rim[:, 2:]
    s, Z = features(points)
    margin, _, _ = occlusion_margins(s, Z, center, radius, F_PX)
    for j, p in enumerate(F_PX * s.reshape(4, 2)):
        nearest = float(np.linalg.norm(rim_px - p, axis=1).min())
        inside = np.linalg.norm(p - F_PX * center[:2] / center[2]) < F_PX * radius / center[2]
        assert margin[j] == pytest.approx(-nearest if inside else nearest, abs=1e-2)


@settings(max_examples=40, deadline=None)
@given(seeds)
def test_margin_rows_match_finite_differences_of_a_camera_motion(seed):
    rng = np.random.default_rng(seed)
    points, center, radius = scene(rng)
    twist = rng.normal(size=6) * np.array([0.1, 0.1, 0.1, 0.3, 0.3, 0.3])
    s, Z = features(points)
    _, rows, drift = occlusion_margins(s, Z, center, radius, F_PX)
    assert np.all(drift == 0.0)  # a static occluder
    h = 1e-6

    def margin_after(dt_s):
        T_moved_old = inverse(exp_se3(twist, dt_s))  # world (= the old camera frame) seen from the moved camera
        moved = points @ T_moved_old[:3, :3].T + T_moved_old[:3, 3]
        center_moved = T_moved_old[:3, :3] @ center + T_moved_old[:3, 3]
        return occlusion_margins(*features(moved), center_moved, radius, F_PX)[0]

    # central differences: O(h²) truncation, so the margin's curvature near the rim cannot fake a mismatch
    np.testing.assert_allclose((margin_after(h) - margin_after(-h)) / (2 * h), rows @ twist, rtol=1e-4, atol=1e-3)


@settings(max_examples=40, deadline=None)
@given(seeds)
def test_drift_matches_finite_differences_of_the_occluder_motion(seed):
    rng = np.random.default_rng(seed)
    points, center, radius = scene(rng)
    velocity = rng.normal(size=3) * 0.1
    s, Z = features(points)
    _, _, drift = occlusion_margins(s, Z, center, radius, F_PX, velocity)
    h = 1e-6
    ahead, _, _ = occlusion_margins(s, Z, center + h * velocity, radius, F_PX)
    behind, _, _ = occlusion_margins(s, Z, center - h * velocity, radius, F_PX)
    np.testing.assert_allclose((ahead - behind) / (2 * h), drift, rtol=1e-4, atol=1e-3)  # central differences


def test_proximity_maps_the_rows_to_joints_through_J_cam():
    rng = np.random.default_rng(5)
    points, center, radius = scene(rng)
    J_cam = rng.normal(size=(6, 7))
    s, Z = features(points)
    _, rows, _ = occlusion_margins(s, Z, center, radius, F_PX)
    prox = occlusion_image_margins(s, Z, center, radius, F_PX, J_cam)
    np.testing.assert_allclose(prox.margin_jacobian, rows @ J_cam)


def test_in_view_only_in_front_and_overlapping_the_image():
    assert occluder_in_view(np.array([0.0, 0.0, 0.2]), 0.01, F_PX, 320, 240)
    assert not occluder_in_view(np.array([0.0, 0.0, -0.2]), 0.01, F_PX, 320, 240)  # behind
    assert not occluder_in_view(np.array([1.0, 0.0, 0.2]), 0.01, F_PX, 320, 240)  # 1000 px to the right
    assert not occluder_in_view(np.array([0.3, 0.0, 0.005]), 0.01, F_PX, 320, 240)  # beside the camera


def context(margin: NDArray[np.float64], A: NDArray[np.float64], qdot_main, P) -> TaskContext:
    occ = ImageMargins(margin_px=margin, margin_jacobian=A, drift_px_s=np.zeros(margin.shape[0]))
    return TaskContext(
        q=np.zeros(A.shape[1]), J_cam=None, qdot_main=qdot_main, projection=DenseProjector(P), occlusion=occ
    )


def task() -> OcclusionAvoidance:
    return OcclusionAvoidance(SAFE_PX, CRIT_PX)


@settings(max_examples=50, deadline=None)
@given(seeds)
def test_zero_outside_the_band(seed):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(4, 7)) * 100.0
    margin = rng.uniform(SAFE_PX, 300.0, 4)
    g = task().joint_velocity(context(margin, A, rng.normal(size=7), np.eye(7)))
    assert np.all(g == 0.0)


@settings(max_examples=50, deadline=None)
@given(seeds, st.floats(min_value=CRIT_PX + 0.5, max_value=SAFE_PX - 0.5))
def test_inside_the_band_the_approach_is_slowed_never_reversed_into_the_occluder(seed, margin_px):
    rng = np.random.default_rng(seed)
    a = rng.normal(size=7) * 100.0
    qdot_main = -a / np.linalg.norm(a) ** 2 * rng.uniform(1.0, 50.0)  # approaching at 1..50 px/s
    g = task().joint_velocity(context(np.array([margin_px]), a[None, :], qdot_main, np.eye(7)))
    approach = a @ qdot_main
    corrected = a @ (qdot_main + g)
    assert a @ g > 0.0  # pushes the margin up
    assert approach < corrected  # slower towards the occluder (or away from it)


def test_a_separating_feature_is_left_alone_inside_the_band():
    a = np.array([[100.0, 0, 0, 0, 0, 0, 0]])
    g = task().joint_velocity(context(np.array([25.0]), a, np.array([0.1, 0, 0, 0, 0, 0, 0]), np.eye(7)))
    assert np.all(g == 0.0)


@pytest.mark.parametrize("edge", [SAFE_PX, CRIT_PX])
def test_continuous_at_the_band_edges(edge):
    rng = np.random.default_rng(11)
    A = rng.normal(size=(1, 7)) * 100.0
    qdot_main = -A[0] / np.linalg.norm(A[0]) ** 2 * 20.0
    gs = [task().joint_velocity(context(np.array([edge + d]), A, qdot_main, np.eye(7))) for d in (-1e-7, 1e-7)]
    assert np.linalg.norm(gs[0] - gs[1]) < 1e-5 * max(1.0, float(np.linalg.norm(gs[0])))


def test_nothing_is_forced_where_the_projector_lets_nothing_through():
    """Under P_e of a full-rank 6-DOF visual task J_cam P_e = 0: every margin row has pivot 0."""
    A = np.array([[100.0, 20.0, 0, 0, 0, 0, 0]])
    g = task().joint_velocity(context(np.array([CRIT_PX - 5.0]), A, -A[0] / 1e4, np.zeros((7, 7))))
    assert np.all(g == 0.0)


def test_parameters_are_checked():
    with pytest.raises(ValueError, match="margin_critical_px < margin_safe_px"):
        OcclusionAvoidance(10.0, 20.0)
    with pytest.raises(ValueError, match="lambda_tune"):
        OcclusionAvoidance(40.0, 15.0, lambda_tune=2.0)


@settings(max_examples=40, deadline=None)
@given(seeds)
def test_margin_critical_is_never_crossed_over_random_main_task_velocities(seed):
    """The occlusion task's own safety property, on the margins' real interaction matrix: the rows of
    occlusion_margins for a random scene (a static disc), the camera twist as the controlled velocity (P = I,
    the large operator's full freedom), integrated m ← m + dt·rows·(v_main + g) from inside the band with a
    random main-task twist (re-drawn with jitter every step) under the band law's step condition: no feature's
    margin goes below margin_critical_px. Where the margins' Gram matrix is near-singular (two features
    equidistant along one direction) nothing is claimed, as for the obstacle task."""
    rng = np.random.default_rng(seed)
    points, center, radius = scene(rng)
    s, Z = features(points)
    _, rows, _ = occlusion_margins(s, Z, center, radius, F_PX)
    t, band = task(), task().band
    M = rows @ rows.T
    if np.min(np.diag(M) / np.einsum("ij,ij->i", rows, rows)) < band.pivot_floor or np.linalg.eigvalsh(M).min() < 1e-3:
        return  # outside the band law's guarantee (its pivots and M positive definite)
    twist_base = rng.uniform(-1.0, 1.0, 6) * np.array([0.05, 0.05, 0.05, 0.2, 0.2, 0.2])
    margin = rng.uniform(band.stop_distance_m, SAFE_PX + 10.0, 4)
    entered = False
    for _ in range(300):
        v_main = twist_base * rng.uniform(0.5, 1.5)
        g = t.joint_velocity(context(margin, rows, v_main, np.eye(6)))
        rate = rows @ (v_main + g)
        speed = max(float(np.abs(rows @ v_main).max()), float(np.abs(rate).max()), 1e-6)
        dt = 0.5 * (1.0 - band.stop_fraction) * band.band_m / speed  # the band law's step condition
        margin = margin + dt * rate
        entered |= bool(np.any(margin < SAFE_PX))
        assert np.all(margin >= CRIT_PX - 1e-9), margin
    assert entered or np.all(margin >= SAFE_PX)
