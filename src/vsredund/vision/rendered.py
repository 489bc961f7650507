"""Features measured on rendered wrist-camera images: MuJoCo renders, OpenCV finds the four corners.

The analytic projection of the true pose is computed beside every detection, as ground truth, to report
the detection error in pixels (``detection_error_px``); it never feeds the controller. A failed
detection raises :class:`ServoStop` ("target lost (reason)"): the loop then sends nothing more.

Depth for L_s: the true depths of the corners by default (``[controller] depth = "current"``), or, with
``estimate_depth``, the depths of the square's pose estimated from the detected corners (IPPE + LM,
:func:`vsredund.vision.pose.estimate_square_pose`, the previous pose deciding the planar ambiguity), as a
real system must; the true depths are then kept beside them for ``depth_error_mm`` only.

:func:`teach_desired` gives the taught s*: the corners detected in the image rendered at the goal.
"""

from __future__ import annotations

from typing import Protocol

import cv2
import numpy as np
from numpy.typing import NDArray

from vsredund.errors import ServoStop
from vsredund.vision.camera import PinholeCamera
from vsredund.vision.corners import CornerTracker, DetectionFailure, detect_square_corners
from vsredund.vision.corrupt import corrupt
from vsredund.vision.features import MIN_DEPTH_M
from vsredund.vision.pose import estimate_square_pose
from vsredund.vision.source import Features

# Neighbourhood of the last tracked corners where a failure's reason is looked at again: half the square's
# size in the image all round (the white plate extends one side beyond the square) plus a few pixels.
_ROI_MARGIN_PER_SIZE = 0.5
_ROI_MARGIN_PX = 4.0
# An estimated pose that reprojects worse than this (RMS, px) does not explain the corners: stop.
_MAX_POSE_REPROJECTION_RMS_PX = 2.0


class WristRenderer(Protocol):
    """What this module needs of a simulator (:class:`vsredund.sim.mujoco.MujocoArm` is one): the wrist camera
    rendered, nothing written (the simulator owns its scene: the plant places the arm, the simulator plays the
    scene events). A test may stand in for it with any object that renders."""

    def render_wrist(self, fovy_deg: float, width: int, height: int) -> NDArray[np.uint8]:
        """The wrist camera's uint8 RGB image, height×width×3, row 0 at the top."""
        ...


# Antialiasing of the wrist image ([vision] antialiasing). Without it an axis-aligned edge (the desired pose
# is fronto-parallel) is only known to ±½ px. Measured on this 2-core machine (EGL software rasteriser, load
# ≈ 7, `python -m vsredund.bench`, GL context made outside the timing), 320×240, panda-case3e:
#   "none":        render 1.3 ms, iteration 2.7 ms; 0.68 px mean / 1.27 px max corner error: does not reach 2e-3;
#   "msaa" (4×):   render 2.9 ms, iteration 4.2 ms (with the skybox left out where the floor hides it,
#                  sim/mujoco/render.py); 0.088 / 0.26 px; the camera's velocities match the analytic run's;
#   "supersample": a 2× larger render without MSAA averaged down with cv2.INTER_AREA (an exact box filter, so
#                  low-res pixel (i, j) is the mean of high-res 2i..2i+1, 2j..2j+1 and the pixel-centre
#                  convention of vision/camera.py holds): render 3.4 ms, iteration 6.5 ms; 0.106 / 0.44 px, but
#                  axis-aligned edges move in ½-px steps, so the angular velocity spikes (2.4× the analytic max on
#                  panda-classic). Default "msaa": the accurate one, and now the faster antialiasing too.
MSAA_SAMPLES = 4  # the software rasteriser gives offsamples = 1, 2, 4 and 8 the same 4-sample image
SUPERSAMPLE = 2


def render_wrist_image(sim: WristRenderer, camera: PinholeCamera, supersample: int = 1) -> NDArray[np.uint8]:
    """The wrist image at the camera's resolution; rendered `supersample`× larger and averaged down if > 1."""
    if supersample == 1:
        return sim.render_wrist(camera.fovy_deg, camera.width_px, camera.height_px)
    big = sim.render_wrist(camera.fovy_deg, camera.width_px * supersample, camera.height_px * supersample)
    return np.asarray(cv2.resize(big, (camera.width_px, camera.height_px), interpolation=cv2.INTER_AREA))


class RenderedFeatures:
    """A :class:`vsredund.vision.source.FeatureSource` that renders the wrist camera and detects the square."""

    def __init__(
        self,
        sim: WristRenderer,
        camera: PinholeCamera,
        corners_target: NDArray[np.float64],
        s_reference: NDArray[np.float64],
        *,
        noise_std_grey: float = 0.0,
        blur_sigma_px: float = 0.0,
        seed: int = 0,
        side_m: float | None = None,
        estimate_depth: bool = False,
        T_cam_target_prior: NDArray[np.float64] | None = None,
        supersample: int = 1,
    ) -> None:
        self.sim = sim
        self.camera = camera
        self.corners_target = corners_target
        self.noise_std_grey = noise_std_grey
        self.blur_sigma_px = blur_sigma_px
        self._rng = np.random.default_rng(seed)
        # Correspondence: the first frame is ordered like the reference features (the desired ones), as a
        # real system would; afterwards each frame is ordered like the previous one (no re-sorting).
        self.tracker = CornerTracker(camera.pixels_from_normalized(s_reference.reshape(4, 2)))
        self.errors_px: list[float] = []  # per corner, against the analytic projection of the true pose
        if side_m is None:
            raise ValueError("side_m (the square's side) is needed to check that the corners form that square")
        self.side_m = side_m
        self.estimate_depth = estimate_depth
        # The IPPE choice: the previous estimate; before the first one, the prior (e.g. the desired pose).
        self._T_prev = None if T_cam_target_prior is None else np.asarray(T_cam_target_prior, dtype=np.float64)
        self.depth_errors_m: list[float] = []  # |Z^ - Z| per corner, estimated depth only
        self.supersample = supersample

    def features(self, q: NDArray[np.float64], T_cam_target: NDArray[np.float64]) -> Features:
        # the simulator holds the scene of this frame (the arm at q, the scene events played: ArmPlant.measure)
        image = render_wrist_image(self.sim, self.camera, self.supersample)
        if self.noise_std_grey > 0.0 or self.blur_sigma_px > 0.0:
            image = corrupt(image, self.noise_std_grey, self.blur_sigma_px, self._rng)
        last_px = self.tracker.corners_px
        detection = self.tracker.update(image)
        if not detection.ok:
            raise ServoStop(f"target lost ({self._reason(image, detection.reason, last_px)})")
        P_cam = self.corners_target @ T_cam_target[:3, :3].T + T_cam_target[:3, 3]
        Z = P_cam[:, 2]
        if np.all(Z > MIN_DEPTH_M):
            truth_px = self.camera.project(P_cam)
            self.errors_px.extend(np.linalg.norm(detection.corners_px - truth_px, axis=1).tolist())
        s = self.camera.normalized_from_pixels(detection.corners_px).reshape(-1)
        # Every frame: the four corners must be the image of a square of the known side (a dark blob merged
        # with the square, e.g. a link of the robot, can still give a clean quadrilateral of wrong shape).
        Z_estimated = self._square_depths(detection.corners_px)
        if self.estimate_depth:
            Z_true, Z = Z, Z_estimated
            self.depth_errors_m.extend(np.abs(Z - Z_true).tolist())
        return Features(s=s, Z=Z, image=image, corners_px=detection.corners_px)

    def _reason(self, image: NDArray[np.uint8], reason: object, last_px: NDArray[np.float64]) -> object:
        """The failure's reason, looked at again near where the target was last seen.

        Without any candidate the detector reports the most alarming failure among *all* dark blobs, and the
        floor's edge along the white plate comes out of the adaptive threshold as a dark blob at the image
        border: an occluded target would read "touches the image border". When the last tracked corners
        (with a margin of half their size, inside the white plate) are clear of the border, the detection is
        repeated on that neighbourhood alone (the rest painted white) and its reason is kept if it is another.
        """
        if reason != DetectionFailure.AT_BORDER or not self.errors_px:
            return reason  # another reason, or the target was never seen (the reference is only a guess)
        lo, hi = last_px.min(axis=0), last_px.max(axis=0)
        margin = _ROI_MARGIN_PER_SIZE * float((hi - lo).max()) + _ROI_MARGIN_PX
        (u0, v0), (u1, v1) = np.floor(lo - margin).astype(int), np.ceil(hi + margin).astype(int)
        height, width = image.shape[:2]
        if u0 < 0 or v0 < 0 or u1 > width - 1 or v1 > height - 1:
            return reason  # the target was already near the border: the reason stands
        roi = np.full_like(image, 255)
        roi[v0 : v1 + 1, u0 : u1 + 1] = image[v0 : v1 + 1, u0 : u1 + 1]
        again = detect_square_corners(roi, last_px)
        return again.reason if not again.ok and again.reason != DetectionFailure.AT_BORDER else reason

    def _square_depths(self, corners_px: NDArray[np.float64]) -> NDArray[np.float64]:
        """Z of the four corners from the square's pose estimated on the detected corners; ServoStop when no
        square of the known side explains them (reprojection above _MAX_POSE_REPROJECTION_RMS_PX)."""
        assert self.side_m is not None
        try:
            pose = estimate_square_pose(corners_px, self.side_m, self.camera, self._T_prev)
        except ValueError as exc:
            raise ServoStop(f"target lost (pose estimation failed: {exc})") from None
        Z = pose.corner_depths_m
        if not (np.all(Z > MIN_DEPTH_M) and pose.reprojection_rms_px <= _MAX_POSE_REPROJECTION_RMS_PX):
            raise ServoStop(
                f"target lost (estimated pose does not fit the corners: depths {np.round(Z, 4).tolist()} m, "
                f"reprojection {pose.reprojection_rms_px:.2f} px RMS)"
            )
        self._T_prev = pose.T_cam_target
        return Z

    def report(self) -> dict[str, float]:
        if not self.errors_px:
            return {}
        e = np.asarray(self.errors_px)
        # scalars, so the regression check can bound each: mean and worst corner error over the run [px]
        out: dict[str, float] = {"detection_error_px": float(e.mean()), "detection_error_px_max": float(e.max())}
        if self.depth_errors_m:
            dz = np.asarray(self.depth_errors_m) * 1e3
            out |= {"depth_error_mm": float(dz.mean()), "depth_error_mm_max": float(dz.max())}
        return out


def teach_desired(
    sim: WristRenderer,
    camera: PinholeCamera,
    s_nominal: NDArray[np.float64],
    *,
    side_m: float,
    T_cam_target_prior: NDArray[np.float64] | None = None,
    supersample: int = 1,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Teach s*: render the arm where the simulator holds it (the caller puts it at the goal configuration),
    detect the square; returns (s*, corners [px], T_cam_target^).

    The detected corners are labelled like the nominal desired features ``s_nominal`` (the user says which
    corner is which once; any in-plane error below 45° is fine); their values come from the image only.
    ``T_cam_target^`` is the pose estimated on them (for Z* when the depth is estimated; the prior, e.g. the
    nominal goal pose, settles IPPE's planar ambiguity near a fronto-parallel view). Nothing of the scene is
    written here. ValueError with the reason when nothing is found.
    """
    image = render_wrist_image(sim, camera, supersample)
    detection = detect_square_corners(image, camera.pixels_from_normalized(s_nominal.reshape(4, 2)))
    if not detection.ok:
        raise ValueError(f"the target is not detected at the goal configuration ({detection.reason})")
    pose = estimate_square_pose(detection.corners_px, side_m, camera, T_cam_target_prior)
    s_star = camera.normalized_from_pixels(detection.corners_px).reshape(-1)
    return s_star, detection.corners_px, pose.T_cam_target
