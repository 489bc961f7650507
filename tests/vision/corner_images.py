"""Synthetic images of the square target shared by the corner tests: poses, the target alone, and each
failure case with the reason the detector must give."""

from __future__ import annotations

import numpy as np

from vsredund.spatial import pose_matrix, rotation_from_thetau
from vsredund.vision.camera import PinholeCamera
from vsredund.vision.corners import DetectionFailure
from vsredund.vision.synthetic import fill_convex_polygon, fill_disc, project_square, render_square

SIDE_M = 0.1
N_POSES = 60


def pose(thetau_deg, t_m):
    return pose_matrix(rotation_from_thetau(np.deg2rad(thetau_deg)), np.asarray(t_m, dtype=float))


def random_visible_pose(rng, cam, margin_px=6.0, min_side_px=20.0):
    """A random pose (tilt up to 40°, any in-plane angle) whose square is fully inside the image."""
    while True:
        thetau_deg = rng.uniform(-1.0, 1.0, 3) * [40.0, 40.0, 180.0]
        t_m = [rng.uniform(-0.1, 0.1), rng.uniform(-0.08, 0.08), rng.uniform(0.3, 0.8)]
        T = pose(thetau_deg, t_m)
        corners_px = project_square(cam, T, SIDE_M)
        inside = np.all(corners_px >= margin_px) and np.all(
            corners_px <= [cam.width_px - 1 - margin_px, cam.height_px - 1 - margin_px]
        )
        if inside and np.linalg.norm(np.roll(corners_px, -1, axis=0) - corners_px, axis=1).min() >= min_side_px:
            return T, corners_px


# --- failures: each reason from a synthetic image ---------------------------------------------------------

CAM = PinholeCamera(320, 240, 60.0)
T_CENTRE = pose([10, -8, 20], [0.0, 0.0, 0.45])
DISTRACTOR_PX = [[20, 20], [60, 22], [58, 62], [18, 60]]


def target_image():
    return render_square(CAM, T_CENTRE, SIDE_M), project_square(CAM, T_CENTRE, SIDE_M)


def side_px(corners_px):
    return float(np.linalg.norm(corners_px[1] - corners_px[0]))


def occluded_corner(grey):
    image, corners_px = target_image()
    fill_disc(image, corners_px[2], 0.25 * side_px(corners_px), grey)
    return image


def occluded_edge(grey):
    image, corners_px = target_image()
    fill_disc(image, (corners_px[0] + corners_px[1]) / 2, 0.15 * side_px(corners_px), grey)
    return image


def with_distractor():
    image, _ = target_image()
    fill_convex_polygon(image, DISTRACTOR_PX, 0)
    return image


FAILURE_CASES = {
    "partly out of view": (
        lambda: render_square(CAM, pose([0, 0, 10], [0.33, 0.0, 0.45]), SIDE_M),
        DetectionFailure.AT_BORDER,
    ),
    "white blob over a corner": (lambda: occluded_corner(255), DetectionFailure.OCCLUDED),
    "black blob over a corner": (lambda: occluded_corner(0), DetectionFailure.OCCLUDED),
    "white blob over an edge": (lambda: occluded_edge(255), DetectionFailure.OCCLUDED),
    "black blob over an edge": (lambda: occluded_edge(0), DetectionFailure.OCCLUDED),
    "too small": (lambda: render_square(CAM, pose([0, 0, 10], [0.0, 0.0, 4.0]), SIDE_M), DetectionFailure.TOO_SMALL),
    "absent": (lambda: np.full((240, 320), 200, dtype=np.uint8), DetectionFailure.NO_TARGET),
    "distractor": (with_distractor, DetectionFailure.AMBIGUOUS),
    "all black": (lambda: np.zeros((240, 320, 3), dtype=np.uint8), DetectionFailure.TOO_DARK),
    "saturated": (lambda: np.full((240, 320), 255, dtype=np.uint8), DetectionFailure.SATURATED),
}
