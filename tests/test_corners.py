"""Corner detection on non-antialiased synthetic renders: sub-pixel accuracy against the exact projection,
correspondence through a full in-plane turn, every failure reason, and robustness to noise and blur."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vsredund.spatial import pose_matrix, rotation_from_thetau
from vsredund.vision.camera import PinholeCamera
from vsredund.vision.corners import (
    CornerDetectorParams,
    CornerTracker,
    DetectionFailure,
    detect_square_corners,
)
from vsredund.vision.corrupt import corrupt
from vsredund.vision.synthetic import fill_convex_polygon, fill_disc, project_square, render_square

SIDE_M = 0.1
N_POSES = 60


def _pose(thetau_deg, t_m):
    return pose_matrix(rotation_from_thetau(np.deg2rad(thetau_deg)), np.asarray(t_m, dtype=float))


def _random_visible_pose(rng, cam, margin_px=6.0, min_side_px=20.0):
    """A random pose (tilt up to 40°, any in-plane angle) whose square is fully inside the image."""
    while True:
        thetau_deg = rng.uniform(-1.0, 1.0, 3) * [40.0, 40.0, 180.0]
        t_m = [rng.uniform(-0.1, 0.1), rng.uniform(-0.08, 0.08), rng.uniform(0.3, 0.8)]
        T = _pose(thetau_deg, t_m)
        corners_px = project_square(cam, T, SIDE_M)
        inside = np.all(corners_px >= margin_px) and np.all(
            corners_px <= [cam.width_px - 1 - margin_px, cam.height_px - 1 - margin_px]
        )
        if inside and np.linalg.norm(np.roll(corners_px, -1, axis=0) - corners_px, axis=1).min() >= min_side_px:
            return T, corners_px


def _errors_px(width_px, height_px, seed, noise_std_grey=0.0, blur_sigma_px=0.0):
    cam = PinholeCamera(width_px, height_px, 60.0)
    rng = np.random.default_rng(seed)
    errors, failures = [], []
    for _ in range(N_POSES):
        T, expected_px = _random_visible_pose(rng, cam)
        image = corrupt(render_square(cam, T, SIDE_M), noise_std_grey, blur_sigma_px, rng)
        detection = detect_square_corners(image, expected_px)
        if detection.ok:
            errors.append(np.linalg.norm(detection.corners_px - expected_px, axis=1))
        else:
            failures.append(detection.reason)
    return np.concatenate(errors) if errors else np.array([np.inf]), failures


@pytest.mark.parametrize(("width_px", "height_px"), [(320, 240), (640, 480)])
def test_subpixel_accuracy_on_random_poses(width_px, height_px):
    errors_px, failures = _errors_px(width_px, height_px, seed=width_px)
    print(f"\n{width_px}×{height_px}: mean {errors_px.mean():.3f} px, max {errors_px.max():.3f} px")
    assert failures == []
    assert errors_px.mean() <= 0.2
    assert errors_px.max() <= 1.0


@pytest.mark.parametrize(("noise_std_grey", "blur_sigma_px"), [(10.0, 0.0), (0.0, 1.0), (8.0, 0.8)])
def test_mild_noise_and_blur_keep_detection_and_accuracy(noise_std_grey, blur_sigma_px):
    errors_px, failures = _errors_px(320, 240, seed=7, noise_std_grey=noise_std_grey, blur_sigma_px=blur_sigma_px)
    print(f"\nnoise {noise_std_grey} grey, blur {blur_sigma_px} px: ", end="")
    print(f"mean {errors_px.mean():.3f} px, max {errors_px.max():.3f} px")
    assert failures == []
    assert errors_px.mean() <= 0.25
    assert errors_px.max() <= 1.2


def test_rgb_and_grey_inputs_give_the_same_corners():
    cam = PinholeCamera(320, 240, 60.0)
    grey = render_square(cam, _pose([10, -5, 20], [0.0, 0.0, 0.5]), SIDE_M, background_grey=230)
    from_grey = detect_square_corners(grey)
    from_rgb = detect_square_corners(np.repeat(grey[:, :, None], 3, axis=2))
    assert from_grey.ok and from_rgb.ok
    np.testing.assert_allclose(from_rgb.corners_px, from_grey.corners_px)


def test_default_order_without_reference_is_the_target_order_for_a_frontal_view():
    cam = PinholeCamera(320, 240, 60.0)
    T = _pose([0, 0, 5], [0.0, 0.0, 0.5])
    detection = detect_square_corners(render_square(cam, T, SIDE_M))
    assert detection.ok
    np.testing.assert_allclose(detection.corners_px, project_square(cam, T, SIDE_M), atol=1.0)


def test_correspondence_survives_a_full_in_plane_turn():
    cam = PinholeCamera(320, 240, 60.0)
    tilt = rotation_from_thetau(np.deg2rad([15.0, -10.0, 0.0]))
    t_m = np.array([0.01, -0.01, 0.5])
    T0 = pose_matrix(tilt, t_m)
    tracker = CornerTracker(project_square(cam, T0, SIDE_M))
    for angle_deg in np.arange(0.0, 365.0, 5.0):
        T = pose_matrix(tilt @ rotation_from_thetau(np.deg2rad([0.0, 0.0, angle_deg])), t_m)
        detection = tracker.update(render_square(cam, T, SIDE_M))
        assert detection.ok, (angle_deg, detection.reason)
        error_px = np.linalg.norm(detection.corners_px - project_square(cam, T, SIDE_M), axis=1)
        assert error_px.max() < 1.0, (angle_deg, error_px)


def test_reference_far_from_the_view_still_gives_the_order_of_the_shape():
    # The desired corners at start-up: elsewhere in the image and 30° turned, the order still matches.
    cam = PinholeCamera(320, 240, 60.0)
    T_desired = _pose([0, 0, 0], [0.0, 0.0, 0.4])
    T_now = _pose([0, 0, 30], [0.06, 0.04, 0.7])
    detection = detect_square_corners(render_square(cam, T_now, SIDE_M), project_square(cam, T_desired, SIDE_M))
    assert detection.ok
    np.testing.assert_allclose(detection.corners_px, project_square(cam, T_now, SIDE_M), atol=1.0)


# --- failures: each reason from a synthetic image ---------------------------------------------------------

CAM = PinholeCamera(320, 240, 60.0)
T_CENTRE = _pose([10, -8, 20], [0.0, 0.0, 0.45])


def _target_image():
    return render_square(CAM, T_CENTRE, SIDE_M), project_square(CAM, T_CENTRE, SIDE_M)


def _side_px(corners_px):
    return float(np.linalg.norm(corners_px[1] - corners_px[0]))


def _occluded_corner(grey):
    image, corners_px = _target_image()
    fill_disc(image, corners_px[2], 0.25 * _side_px(corners_px), grey)
    return image


def _occluded_edge(grey):
    image, corners_px = _target_image()
    fill_disc(image, (corners_px[0] + corners_px[1]) / 2, 0.15 * _side_px(corners_px), grey)
    return image


def _with_distractor():
    image, _ = _target_image()
    fill_convex_polygon(image, [[20, 20], [60, 22], [58, 62], [18, 60]], 0)
    return image


FAILURE_CASES = {
    "partly out of view": (
        lambda: render_square(CAM, _pose([0, 0, 10], [0.33, 0.0, 0.45]), SIDE_M),
        DetectionFailure.AT_BORDER,
    ),
    "white blob over a corner": (lambda: _occluded_corner(255), DetectionFailure.OCCLUDED),
    "black blob over a corner": (lambda: _occluded_corner(0), DetectionFailure.OCCLUDED),
    "white blob over an edge": (lambda: _occluded_edge(255), DetectionFailure.OCCLUDED),
    "black blob over an edge": (lambda: _occluded_edge(0), DetectionFailure.OCCLUDED),
    "too small": (lambda: render_square(CAM, _pose([0, 0, 10], [0.0, 0.0, 4.0]), SIDE_M), DetectionFailure.TOO_SMALL),
    "absent": (lambda: np.full((240, 320), 200, dtype=np.uint8), DetectionFailure.NO_TARGET),
    "distractor": (_with_distractor, DetectionFailure.AMBIGUOUS),
    "all black": (lambda: np.zeros((240, 320, 3), dtype=np.uint8), DetectionFailure.TOO_DARK),
    "saturated": (lambda: np.full((240, 320), 255, dtype=np.uint8), DetectionFailure.SATURATED),
}


@pytest.mark.parametrize("case", FAILURE_CASES)
def test_each_failure_reason_is_reported(case):
    make_image, reason = FAILURE_CASES[case]
    detection = detect_square_corners(make_image())
    assert not detection.ok
    assert detection.reason == reason
    assert np.all(np.isnan(detection.corners_px))


def test_the_unoccluded_target_is_found():
    image, corners_px = _target_image()
    detection = detect_square_corners(image)
    assert detection.ok and detection.reason is None
    assert np.linalg.norm(detection.corners_px - corners_px, axis=1).max() < 1.0


def test_a_clearly_nearest_candidate_is_kept_despite_a_distractor():
    _, corners_px = _target_image()
    detection = detect_square_corners(_with_distractor(), corners_px)
    assert detection.ok
    assert np.linalg.norm(detection.corners_px - corners_px, axis=1).max() < 1.0
    # A reference halfway between the two candidates cannot choose.
    distractor_px = np.array([[20, 20], [60, 22], [58, 62], [18, 60]], dtype=float)
    halfway = (corners_px + distractor_px) / 2
    assert detect_square_corners(_with_distractor(), halfway).reason == DetectionFailure.AMBIGUOUS


def test_tracker_keeps_its_corners_through_a_failed_frame():
    image, corners_px = _target_image()
    tracker = CornerTracker(corners_px)
    assert tracker.update(image).ok
    tracked = tracker.corners_px
    assert tracker.update(_occluded_corner(255)).reason == DetectionFailure.OCCLUDED
    np.testing.assert_array_equal(tracker.corners_px, tracked)


@settings(max_examples=40, deadline=None)
@given(
    height_px=st.integers(1, 60),
    width_px=st.integers(1, 80),
    seed=st.integers(0, 2**32 - 1),
    n_shapes=st.integers(0, 4),
)
def test_never_raises_and_never_returns_nan_corners_when_ok(height_px, width_px, seed, n_shapes):
    rng = np.random.default_rng(seed)
    image = rng.integers(0, 256, size=(height_px, width_px), dtype=np.uint8)
    if seed % 2:
        image[:] = rng.integers(0, 256)
    for _ in range(n_shapes):
        polygon = rng.uniform([-10, -10], [width_px + 10, height_px + 10], size=(int(rng.integers(3, 6)), 2))
        fill_convex_polygon(image, polygon, int(rng.integers(0, 256)))
    detection = detect_square_corners(image)
    assert detection.ok == (detection.reason is None)
    if detection.ok:
        assert np.all(np.isfinite(detection.corners_px))


def test_corrupt_names_its_units_and_validates():
    image = np.full((20, 20), 128, dtype=np.uint8)
    noisy = corrupt(image, noise_std_grey=10.0, blur_sigma_px=0.0, rng=np.random.default_rng(0))
    assert noisy.dtype == np.uint8 and 7.0 < noisy.astype(float).std() < 13.0
    with pytest.raises(ValueError):
        corrupt(image, noise_std_grey=-1.0, blur_sigma_px=0.0, rng=np.random.default_rng(0))


def test_wrong_image_type_is_a_value_error():
    with pytest.raises(ValueError):
        detect_square_corners(np.zeros((10, 10), dtype=np.float32))


def test_lighting_gradient_and_a_grey_target_are_tolerated():
    image, corners_px = _target_image()
    shading = np.linspace(0.45, 1.0, image.shape[1])[None, :]  # the light falls off across the image
    lit = np.where(image > 0, 255.0 * shading, 40.0 * shading)
    detection = detect_square_corners(np.rint(lit).astype(np.uint8), corners_px)
    assert detection.ok, detection.reason
    assert np.linalg.norm(detection.corners_px - corners_px, axis=1).max() < 1.0


def test_a_blob_inside_the_target_does_not_disturb_its_corners():
    image, corners_px = _target_image()
    fill_disc(image, corners_px.mean(axis=0), 0.2 * _side_px(corners_px), 255)
    detection = detect_square_corners(image, corners_px)
    assert detection.ok, detection.reason
    assert np.linalg.norm(detection.corners_px - corners_px, axis=1).max() < 1.0


# --- the window around the reference: same answers as the whole image, and the speed it buys ---------------

WHOLE_IMAGE = CornerDetectorParams(use_roi=False)


def _assert_same_detection(a, b):
    assert (a.ok, a.reason) == (b.ok, b.reason)
    np.testing.assert_array_equal(a.corners_px, b.corners_px)


def _distractor_away(image, corners_px):
    """A square of half the target's size in the image corner farthest from the target, if it stays clear."""
    height, width = image.shape
    half_px = 0.25 * float(np.linalg.norm(corners_px[1] - corners_px[0]))
    inset = half_px + 8.0
    centres = np.array(
        [
            [inset, inset],
            [width - 1 - inset, inset],
            [inset, height - 1 - inset],
            [width - 1 - inset, height - 1 - inset],
        ]
    )
    centre = centres[np.argmax(np.linalg.norm(centres - corners_px.mean(axis=0), axis=1))]
    square = centre + half_px * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]])
    lo, hi = corners_px.min(axis=0) - 4.0, corners_px.max(axis=0) + 4.0
    if np.any(square.max(axis=0) < lo) or np.any(square.min(axis=0) > hi):  # the boxes do not overlap
        fill_convex_polygon(image, square, 0)


@pytest.mark.parametrize(("width_px", "height_px"), [(320, 240), (640, 480)])
def test_the_window_search_gives_the_whole_image_answer_and_is_taken_when_tracking(width_px, height_px, monkeypatch):
    import vsredund.vision.corners.detect as corners_module

    whole_searches = []
    detect_whole = corners_module._detect_whole
    monkeypatch.setattr(corners_module, "_detect_whole", lambda *args: whole_searches.append(1) or detect_whole(*args))
    cam = PinholeCamera(width_px, height_px, 60.0)
    rng = np.random.default_rng(width_px + 1)
    for i in range(N_POSES):
        T, expected_px = _random_visible_pose(rng, cam)
        image = render_square(cam, T, SIDE_M, background_grey=230)
        if i % 2:
            _distractor_away(image, expected_px)
        previous_px = expected_px + rng.normal(0.0, 1.5, (4, 2))  # the last frame's corners, a few px off
        windowed = detect_square_corners(image, previous_px)
        assert windowed.ok, windowed.reason
        _assert_same_detection(windowed, detect_square_corners(image, previous_px, WHOLE_IMAGE))
    assert whole_searches == [1] * N_POSES  # only the comparisons: tracking never searched the whole image


@pytest.mark.parametrize("case", FAILURE_CASES)
def test_with_a_reference_every_failure_still_reports_the_whole_image_reason(case):
    make_image, _ = FAILURE_CASES[case]
    image = make_image()
    reference_px = project_square(CAM, T_CENTRE, SIDE_M)
    _assert_same_detection(
        detect_square_corners(image, reference_px), detect_square_corners(image, reference_px, WHOLE_IMAGE)
    )


def test_a_blob_cut_by_the_window_or_a_jump_sends_the_search_to_the_whole_image(monkeypatch):
    import vsredund.vision.corners.detect as corners_module

    whole_searches = []
    detect_whole = corners_module._detect_whole
    monkeypatch.setattr(corners_module, "_detect_whole", lambda *args: whole_searches.append(1) or detect_whole(*args))
    image, corners_px = _target_image()
    lo, hi = corners_px.min(axis=0), corners_px.max(axis=0)
    # A square blob straddling the window's right edge (24 px beyond the corners' box), and a reference 30 px
    # off, as after a jump: both are answered by the whole image.
    u = hi[0] + 24.0
    fill_convex_polygon(image, [[u - 15, lo[1]], [u + 15, lo[1]], [u + 15, lo[1] + 30], [u - 15, lo[1] + 30]], 0)
    for reference_px in (corners_px, corners_px + np.array([30.0, 0.0])):
        whole_searches.clear()
        windowed = detect_square_corners(image, reference_px)
        assert whole_searches == [1]
        _assert_same_detection(windowed, detect_square_corners(image, reference_px, WHOLE_IMAGE))


@settings(max_examples=40, deadline=None)
@given(
    height_px=st.integers(1, 60),
    width_px=st.integers(1, 80),
    channels=st.sampled_from([0, 3]),
    seed=st.integers(0, 2**32 - 1),
)
def test_the_window_search_never_raises_whatever_the_reference(height_px, width_px, channels, seed):
    rng = np.random.default_rng(seed)
    image = np.full((height_px, width_px), int(rng.integers(0, 256)), dtype=np.uint8)
    for _ in range(int(rng.integers(0, 4))):
        polygon = rng.uniform([-10, -10], [width_px + 10, height_px + 10], size=(int(rng.integers(3, 6)), 2))
        fill_convex_polygon(image, polygon, int(rng.integers(0, 256)))
    if channels:
        image = np.repeat(image[:, :, None], channels, axis=2)
    # References inside, across and outside the image, of any size.
    reference_px = rng.uniform([-30, -30], [width_px + 30, height_px + 30], size=(4, 2))
    detection = detect_square_corners(image, reference_px)
    assert detection.ok == (detection.reason is None)
    if detection.ok:
        assert np.all(np.isfinite(detection.corners_px))


def test_tracker_refuses_a_jump_to_another_square():
    """Once tracking, a detection far from the tracked corners (the target hidden, another square in view)
    is refused as JUMPED rather than servoed on; the tracked corners stay where they were."""
    from vsredund.spatial import pose_from_vector
    from vsredund.vision.camera import PinholeCamera
    from vsredund.vision.corners import CornerTracker, DetectionFailure
    from vsredund.vision.synthetic import project_square, render_square

    camera = PinholeCamera(320, 240, 60.0)
    here = pose_from_vector(np.array([-0.05, 0.0, 0.5, 0.0, 0.0, 0.0]))
    there = pose_from_vector(np.array([0.08, 0.03, 0.5, 0.0, 0.0, 0.0]))  # the "other square", ~50 px away
    tracker = CornerTracker(project_square(camera, here, 0.1))
    assert tracker.update(render_square(camera, here, 0.1)).ok
    before = tracker.corners_px
    result = tracker.update(render_square(camera, there, 0.1))
    assert not result.ok and result.reason is DetectionFailure.JUMPED
    np.testing.assert_array_equal(tracker.corners_px, before)
    small_move = pose_from_vector(np.array([-0.048, 0.001, 0.5, 0.0, 0.0, 1.0]))
    assert tracker.update(render_square(camera, small_move, 0.1)).ok  # ordinary servo motion is tracked
