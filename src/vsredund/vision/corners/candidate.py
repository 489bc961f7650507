"""Step 3 of the detector, and the hand-over to step 4: one dark blob becomes a refined square candidate, or
the reason it cannot be the target.

A blob must give a coarse polygon (``approxPolyDP``) that is a convex quadrilateral of sensible shape, clear
of the image border; :mod:`.refine` then makes its corners sub-pixel.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from vsredund.vision.corners.blobs import is_noise
from vsredund.vision.corners.quad import NEXT, is_square_like, signed_area
from vsredund.vision.corners.refine import patch_margin_px, refine_quad
from vsredund.vision.corners.types import CornerDetectorParams, DetectionFailure

# A contour's bounding box: (u_min, v_min, u_max, v_max), inclusive [px].
_Bounds = tuple[int, int, int, int]


@dataclass(frozen=True)
class View:
    """The grey levels the detector reads: the whole image, or a crop of it around the reference, placed by
    its top-left pixel (u0, v0). Contours and corners are always in whole-image pixels."""

    grey: NDArray[np.uint8]
    u0: int
    v0: int
    width_px: int  # of the whole image
    height_px: int


@dataclass(frozen=True)
class Candidate:
    corners_px: NDArray[np.float64]  # clockwise on screen, refined
    edge_rms_px: float


def examine_blobs(
    contours: list[NDArray[np.intc]], view: View, params: CornerDetectorParams
) -> tuple[list[Candidate], set[DetectionFailure]]:
    """The candidates among the blobs' outer contours (noise specks skipped), and what was wrong with the
    others."""
    candidates: list[Candidate] = []
    failures: set[DetectionFailure] = set()
    for contour in contours:
        if is_noise(contour, params):
            continue
        examined = _examine_blob(contour, view, params)
        if isinstance(examined, Candidate):
            candidates.append(examined)
        else:
            failures.add(examined)
    return candidates, failures


def _examine_blob(contour: NDArray[np.intc], view: View, params: CornerDetectorParams) -> Candidate | DetectionFailure:
    """Turn one dark blob's outer contour (image px) into a refined square candidate, or say what is wrong
    with it."""
    u_min, v_min, box_width, box_height = cv2.boundingRect(contour)
    bounds = (u_min, v_min, u_min + box_width - 1, v_min + box_height - 1)
    quad = _coarse_quad(contour, bounds, view, params)
    if isinstance(quad, DetectionFailure):
        return quad
    patch, origin_px = _patch_around(bounds, view, params)
    refined = refine_quad(patch, origin_px, quad, params)
    if refined is None:
        return DetectionFailure.OCCLUDED
    # The profiles of a corner within R of the border would read replicated border pixels.
    margin_px = params.profile_half_length_px
    corners = refined.corners_px
    if (
        corners.min() < margin_px
        or corners[:, 0].max() > view.width_px - 1 - margin_px
        or corners[:, 1].max() > view.height_px - 1 - margin_px
    ):
        return DetectionFailure.AT_BORDER
    return Candidate(corners_px=corners, edge_rms_px=refined.edge_rms_px)


def _coarse_quad(
    contour: NDArray[np.intc], bounds: _Bounds, view: View, params: CornerDetectorParams
) -> NDArray[np.float64] | DetectionFailure:
    """The blob's coarse polygon as a square-like quadrilateral, clockwise on screen (image px), or why not."""
    u_min, v_min, u_max, v_max = bounds
    if u_min <= 0 or v_min <= 0 or u_max >= view.width_px - 1 or v_max >= view.height_px - 1:
        return DetectionFailure.AT_BORDER
    area_px2 = cv2.contourArea(contour)
    if area_px2 < params.min_side_px**2:
        return DetectionFailure.TOO_SMALL
    polygon = cv2.approxPolyDP(contour, params.polygon_epsilon_fraction * cv2.arcLength(contour, True), True)
    if polygon.shape[0] != 4:
        return DetectionFailure.OCCLUDED
    quad = polygon[:, 0, :].astype(np.float64)
    if signed_area(quad) < 0.0:
        quad = quad[::-1]
    if not is_square_like(quad, params):
        return DetectionFailure.OCCLUDED
    side_vec = quad[NEXT] - quad
    if np.hypot(side_vec[:, 0], side_vec[:, 1]).min() < params.min_side_px:
        return DetectionFailure.TOO_SMALL
    return quad


def _patch_around(
    bounds: _Bounds, view: View, params: CornerDetectorParams
) -> tuple[NDArray[np.float32], NDArray[np.float64]]:
    """A float copy of the grey levels the refinement of the blob within ``bounds`` may read, and the image px
    of its top-left pixel: a copy around this blob only, not of the whole image."""
    u_min, v_min, u_max, v_max = bounds
    reach = patch_margin_px(params)
    pu0, pv0 = max(u_min - reach, view.u0), max(v_min - reach, view.v0)
    pu1 = min(u_max + reach + 1, view.u0 + view.grey.shape[1])
    pv1 = min(v_max + reach + 1, view.v0 + view.grey.shape[0])
    patch = view.grey[pv0 - view.v0 : pv1 - view.v0, pu0 - view.u0 : pu1 - view.u0].astype(np.float32)
    return patch, np.array([pu0, pv0], dtype=np.float64)
