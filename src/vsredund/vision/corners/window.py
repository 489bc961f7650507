"""The detector's fast path when tracking: steps 1–5 on a window around the reference corners only, which
is most of the speed at 640×480.

The window's answer is taken only when it provably equals the whole image's (see :func:`detect_near`);
otherwise — first frame, a jump, a blob cut by the window, any failure — the caller searches the whole
image, so every failure reason is the whole image's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from vsredund.vision.corners.blobs import blur, contrast_failure, dark_blobs, grey_levels, threshold_block_px
from vsredund.vision.corners.candidate import View, examine_blobs
from vsredund.vision.corners.choice import choose, detection_from
from vsredund.vision.corners.refine import patch_margin_px
from vsredund.vision.corners.types import CornerDetection, CornerDetectorParams, DetectionFailure


@dataclass(frozen=True)
class _Window:
    """Pixel columns u0 ≤ u < u1 and rows v0 ≤ v < v1 of the image, and the margin M [px] that grew the
    reference's bounding box into them."""

    u0: int
    v0: int
    u1: int
    v1: int
    margin_px: float


def detect_near(
    image: NDArray[np.uint8], reference: NDArray[np.float64], params: CornerDetectorParams
) -> CornerDetection | None:
    """Steps 1–5 on a window around the reference, or None when only the whole image can answer.

    The window is the reference's bounding box grown by a margin M on every side. Its answer is the whole
    image's, because it is kept only when (a) no blob touches the window's edge inside the image (a blob
    cut there may be, or hide, a candidate), and (b) the chosen candidate is within ``ambiguity_ratio``·M of
    the reference: any blob wholly outside the window has all its corners farther than M from the
    reference's, so it could neither be nearer nor make the choice ambiguous. Blobs inside the window are
    examined as on the whole image; only their coarse polygon may differ by a pixel where the binarisation's
    local mean reaches the window's edge, and the refinement does not depend on it. Any failure here is
    left to the whole image, whose reason is then the one reported.
    """
    height, width = image.shape[:2]
    window = _window_around(reference, width, height, params)
    if window is None:
        return None
    view = _view_of(image, window, params)
    blurred = blur(view.grey[window.v0 - view.v0 : window.v1 - view.v0, window.u0 - view.u0 : window.u1 - view.u0])
    if contrast_failure(blurred, params) is not None:
        return None
    contours = dark_blobs(blurred, threshold_block_px(height, width), (window.u0, window.v0), params)
    if _any_cut(contours, window, width, height):
        return None
    candidates, _ = examine_blobs(contours, view, params)
    if not candidates:
        return None
    choice = choose(candidates, reference, params)
    if isinstance(choice, DetectionFailure) or choice.distance_px > params.ambiguity_ratio * window.margin_px:
        return None
    return detection_from(choice)


def _window_around(
    reference: NDArray[np.float64], width: int, height: int, params: CornerDetectorParams
) -> _Window | None:
    """The reference's bounding box grown by the margin and clipped to the image, or None when the reference
    is (nearly) out of the image."""
    low_px, high_px = reference.min(axis=0), reference.max(axis=0)
    margin_px = max(params.roi_margin_px, params.roi_margin_fraction * float((high_px - low_px).max()))
    u0, v0 = max(0, math.floor(low_px[0] - margin_px)), max(0, math.floor(low_px[1] - margin_px))
    u1 = min(width, math.ceil(high_px[0] + margin_px) + 1)
    v1 = min(height, math.ceil(high_px[1] + margin_px) + 1)
    if u1 - u0 < 3 or v1 - v0 < 3:
        return None
    return _Window(u0, v0, u1, v1, margin_px)


def _view_of(image: NDArray[np.uint8], window: _Window, params: CornerDetectorParams) -> View:
    """The grey crop the window's blobs are refined in: the window plus the pixels a blob's refinement reads
    beyond it. Only this crop is converted to grey."""
    height, width = image.shape[:2]
    reach = patch_margin_px(params)
    cu0, cv0 = max(0, window.u0 - reach), max(0, window.v0 - reach)
    cu1, cv1 = min(width, window.u1 + reach), min(height, window.v1 + reach)
    return View(grey_levels(image[cv0:cv1, cu0:cu1]), cu0, cv0, width, height)


def _any_cut(contours: list[NDArray[np.intc]], window: _Window, width: int, height: int) -> bool:
    """Whether a contour reaches one of the window's edges that are not the image's (a blob cut there)."""
    # -1 and the image size are never reached: an edge of the window on the image's edge cuts nothing.
    edge_u0, edge_v0 = (window.u0 if window.u0 > 0 else -1), (window.v0 if window.v0 > 0 else -1)
    edge_u1 = window.u1 - 1 if window.u1 < width else width
    edge_v1 = window.v1 - 1 if window.v1 < height else height
    for contour in contours:
        bu, bv, bw, bh = cv2.boundingRect(contour)
        if bu <= edge_u0 or bv <= edge_v0 or bu + bw - 1 >= edge_u1 or bv + bh - 1 >= edge_v1:
            return True
    return False
