"""Every failure reason of the corner detector from a synthetic image, the choice among candidates, and the
guarantee that image content never makes it raise."""

from __future__ import annotations

import numpy as np
import pytest
from corner_images import DISTRACTOR_PX, FAILURE_CASES, target_image, with_distractor
from hypothesis import given, settings
from hypothesis import strategies as st

from vsredund.vision.corners import DetectionFailure, detect_square_corners
from vsredund.vision.synthetic import fill_convex_polygon


@pytest.mark.parametrize("case", FAILURE_CASES)
def test_each_failure_reason_is_reported(case):
    make_image, reason = FAILURE_CASES[case]
    detection = detect_square_corners(make_image())
    assert not detection.ok
    assert detection.reason == reason
    assert np.all(np.isnan(detection.corners_px))


def test_the_unoccluded_target_is_found():
    image, corners_px = target_image()
    detection = detect_square_corners(image)
    assert detection.ok and detection.reason is None
    assert np.linalg.norm(detection.corners_px - corners_px, axis=1).max() < 1.0


def test_a_clearly_nearest_candidate_is_kept_despite_a_distractor():
    _, corners_px = target_image()
    detection = detect_square_corners(with_distractor(), corners_px)
    assert detection.ok
    assert np.linalg.norm(detection.corners_px - corners_px, axis=1).max() < 1.0
    # A reference halfway between the two candidates cannot choose.
    halfway = (corners_px + np.array(DISTRACTOR_PX, dtype=float)) / 2
    assert detect_square_corners(with_distractor(), halfway).reason == DetectionFailure.AMBIGUOUS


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


def test_wrong_image_type_is_a_value_error():
    with pytest.raises(ValueError):
        detect_square_corners(np.zeros((10, 10), dtype=np.float32))
