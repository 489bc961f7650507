"""The window around the reference: the same answers as the whole image, taken when tracking, and left to
the whole image when a blob is cut by the window or the target jumped."""

from __future__ import annotations

import numpy as np
import pytest
from corner_images import CAM, FAILURE_CASES, N_POSES, SIDE_M, T_CENTRE, random_visible_pose, target_image
from hypothesis import given, settings
from hypothesis import strategies as st

import vsredund.vision.corners.detect as detect_module
from vsredund.vision.camera import PinholeCamera
from vsredund.vision.corners import CornerDetectorParams, detect_square_corners
from vsredund.vision.synthetic import fill_convex_polygon, project_square, render_square

WHOLE_IMAGE = CornerDetectorParams(use_roi=False)


def _assert_same_detection(a, b):
    assert (a.ok, a.reason) == (b.ok, b.reason)
    np.testing.assert_array_equal(a.corners_px, b.corners_px)


def _count_whole_image_searches(monkeypatch):
    """A list that gets one entry per whole-image search from now on."""
    whole_searches = []
    detect_whole = detect_module._detect_whole
    monkeypatch.setattr(detect_module, "_detect_whole", lambda *args: whole_searches.append(1) or detect_whole(*args))
    return whole_searches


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
    whole_searches = _count_whole_image_searches(monkeypatch)
    cam = PinholeCamera(width_px, height_px, 60.0)
    rng = np.random.default_rng(width_px + 1)
    for i in range(N_POSES):
        T, expected_px = random_visible_pose(rng, cam)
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
    whole_searches = _count_whole_image_searches(monkeypatch)
    image, corners_px = target_image()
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
