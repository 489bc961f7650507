"""Correspondence: the detected corners come in the target's order, without a reference for a frontal view,
through a full in-plane turn when tracked, and from a reference far from the current view."""

from __future__ import annotations

import numpy as np
from corner_images import SIDE_M, pose

from vsredund.spatial import pose_matrix, rotation_from_thetau
from vsredund.vision.camera import PinholeCamera
from vsredund.vision.corners import CornerTracker, detect_square_corners
from vsredund.vision.synthetic import project_square, render_square


def test_default_order_without_reference_is_the_target_order_for_a_frontal_view():
    cam = PinholeCamera(320, 240, 60.0)
    T = pose([0, 0, 5], [0.0, 0.0, 0.5])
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
    T_desired = pose([0, 0, 0], [0.0, 0.0, 0.4])
    T_now = pose([0, 0, 30], [0.06, 0.04, 0.7])
    detection = detect_square_corners(render_square(cam, T_now, SIDE_M), project_square(cam, T_desired, SIDE_M))
    assert detection.ok
    np.testing.assert_allclose(detection.corners_px, project_square(cam, T_now, SIDE_M), atol=1.0)
