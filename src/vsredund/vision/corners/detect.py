"""The detector's entry point, :func:`detect_square_corners`, and its whole-image search (steps 1–5)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsredund.vision.corners.blobs import (
    blur,
    check_image,
    contrast_failure,
    dark_blobs,
    grey_levels,
    threshold_block_px,
)
from vsredund.vision.corners.candidate import View, examine_blobs
from vsredund.vision.corners.choice import choose, detection_from
from vsredund.vision.corners.types import CornerDetection, CornerDetectorParams, DetectionFailure, failed_detection
from vsredund.vision.corners.window import detect_near

# Without any candidate, the most informative failure first: a big blob at the border or not clean beats a
# small one.
_FAILURE_PRIORITY = (DetectionFailure.AT_BORDER, DetectionFailure.OCCLUDED, DetectionFailure.TOO_SMALL)


def detect_square_corners(
    image: NDArray[np.uint8],
    reference_corners_px: ArrayLike | None = None,
    params: CornerDetectorParams | None = None,
) -> CornerDetection:
    """The four sub-pixel corners of the black square in ``image`` (uint8, grey or RGB).

    ``reference_corners_px`` (4×2, e.g. the previous frame's corners) fixes the corner order and picks
    the target among several square-like blobs when one is clearly nearest; without it, several
    candidates are ambiguous. With it, a window around it is searched first (``params.use_roi``), which
    gives the same answer as the whole image, only faster. Never raises for the image's *content* (only for a
    wrong dtype or shape): every failure comes back as ``ok=False`` with a :class:`DetectionFailure`.
    """
    params = params or CornerDetectorParams()
    reference = None if reference_corners_px is None else np.asarray(reference_corners_px, dtype=np.float64)
    if reference is not None and (reference.shape != (4, 2) or not np.all(np.isfinite(reference))):
        raise ValueError(f"reference_corners_px must be a finite (4, 2) array, got {reference.shape}")
    check_image(image)
    if reference is not None and params.use_roi:
        detection = detect_near(image, reference, params)
        if detection is not None:
            return detection
    return _detect_whole(grey_levels(image), reference, params)


def _detect_whole(
    grey: NDArray[np.uint8], reference: NDArray[np.float64] | None, params: CornerDetectorParams
) -> CornerDetection:
    """Steps 1–5 on the whole image: the reference answer, every failure reason included."""
    height, width = grey.shape
    blurred = blur(grey)
    reason = contrast_failure(blurred, params)
    if reason is not None:
        return failed_detection(reason)
    contours = dark_blobs(blurred, threshold_block_px(height, width), (0, 0), params)
    candidates, failures = examine_blobs(contours, View(grey, 0, 0, width, height), params)
    if not candidates:
        for reason in _FAILURE_PRIORITY:
            if reason in failures:
                return failed_detection(reason)
        return failed_detection(DetectionFailure.NO_TARGET)
    return detection_from(choose(candidates, reference, params))
