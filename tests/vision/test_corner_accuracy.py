"""Corner detection on non-antialiased synthetic renders: sub-pixel accuracy against the exact projection,
on grey and RGB input, and robustness to noise, blur, a lighting gradient and a hole in the target."""

from __future__ import annotations

import numpy as np
import pytest
from corner_images import N_POSES, SIDE_M, pose, random_visible_pose, side_px, target_image

from vsredund.vision.camera import PinholeCamera
from vsredund.vision.corners import detect_square_corners
from vsredund.vision.corrupt import corrupt
from vsredund.vision.synthetic import fill_disc, render_square


def _errors_px(width_px, height_px, seed, noise_std_grey=0.0, blur_sigma_px=0.0):
    cam = PinholeCamera(width_px, height_px, 60.0)
    rng = np.random.default_rng(seed)
    errors, failures = [], []
    for _ in range(N_POSES):
        T, expected_px = random_visible_pose(rng, cam)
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
    grey = render_square(cam, pose([10, -5, 20], [0.0, 0.0, 0.5]), SIDE_M, background_grey=230)
    from_grey = detect_square_corners(grey)
    from_rgb = detect_square_corners(np.repeat(grey[:, :, None], 3, axis=2))
    assert from_grey.ok and from_rgb.ok
    np.testing.assert_allclose(from_rgb.corners_px, from_grey.corners_px)


def test_lighting_gradient_and_a_grey_target_are_tolerated():
    image, corners_px = target_image()
    shading = np.linspace(0.45, 1.0, image.shape[1])[None, :]  # the light falls off across the image
    lit = np.where(image > 0, 255.0 * shading, 40.0 * shading)
    detection = detect_square_corners(np.rint(lit).astype(np.uint8), corners_px)
    assert detection.ok, detection.reason
    assert np.linalg.norm(detection.corners_px - corners_px, axis=1).max() < 1.0


def test_a_blob_inside_the_target_does_not_disturb_its_corners():
    image, corners_px = target_image()
    fill_disc(image, corners_px.mean(axis=0), 0.2 * side_px(corners_px), 255)
    detection = detect_square_corners(image, corners_px)
    assert detection.ok, detection.reason
    assert np.linalg.norm(detection.corners_px - corners_px, axis=1).max() < 1.0
