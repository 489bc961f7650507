"""CornerTracker: the tracked corners survive a failed frame, and a jump to another square is refused."""

from __future__ import annotations

import numpy as np
from corner_images import occluded_corner, target_image

from vsredund.spatial import pose_from_vector
from vsredund.vision.camera import PinholeCamera
from vsredund.vision.corners import CornerTracker, DetectionFailure
from vsredund.vision.synthetic import project_square, render_square


def test_tracker_keeps_its_corners_through_a_failed_frame():
    image, corners_px = target_image()
    tracker = CornerTracker(corners_px)
    assert tracker.update(image).ok
    tracked = tracker.corners_px
    assert tracker.update(occluded_corner(255)).reason == DetectionFailure.OCCLUDED
    np.testing.assert_array_equal(tracker.corners_px, tracked)


def test_tracker_refuses_a_jump_to_another_square():
    """Once tracking, a detection far from the tracked corners (the target hidden, another square in view)
    is refused as JUMPED rather than servoed on; the tracked corners stay where they were."""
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
