"""Step 5 of the detector: which candidate is the target, and which of its corners is which.

The corners are ordered like a reference (the previous frame's corners) by the cyclic shift that best
matches it, keeping the orientation — never re-sorted by image position, so the order survives any in-plane
rotation made in small steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from vsredund.vision.corners.candidate import Candidate
from vsredund.vision.corners.quad import SHIFTS, signed_area
from vsredund.vision.corners.types import CornerDetection, CornerDetectorParams, DetectionFailure, failed_detection


@dataclass(frozen=True)
class Choice:
    corners_px: NDArray[np.float64]  # in the reference's order (canonical without a reference)
    edge_rms_px: float
    distance_px: float  # mean corner distance to the reference (0 without one)


def choose(
    candidates: list[Candidate], reference: NDArray[np.float64] | None, params: CornerDetectorParams
) -> Choice | DetectionFailure:
    """The target among the candidates: the only one, or the clearly nearest to the reference."""
    if reference is None:
        if len(candidates) > 1:
            return DetectionFailure.AMBIGUOUS
        return Choice(_canonical_order(candidates[0].corners_px), candidates[0].edge_rms_px, 0.0)
    ordered = [_order_like(c.corners_px, reference) for c in candidates]
    distance_px = np.array([np.linalg.norm(o - reference, axis=1).mean() for o in ordered])
    nearest = int(np.argmin(distance_px))
    if len(candidates) > 1:
        second = float(np.partition(distance_px, 1)[1])
        if distance_px[nearest] > params.ambiguity_ratio * second:
            return DetectionFailure.AMBIGUOUS
    return Choice(ordered[nearest], candidates[nearest].edge_rms_px, float(distance_px[nearest]))


def detection_from(choice: Choice | DetectionFailure) -> CornerDetection:
    """The detector's answer for a choice (a NaN corner, from nearly parallel sides, counts as occluded)."""
    if isinstance(choice, DetectionFailure):
        return failed_detection(choice)
    if not np.all(np.isfinite(choice.corners_px)):
        return failed_detection(DetectionFailure.OCCLUDED)
    return CornerDetection(ok=True, corners_px=choice.corners_px, edge_rms_px=choice.edge_rms_px, reason=None)


def _order_like(corners_px: NDArray[np.float64], reference_px: NDArray[np.float64]) -> NDArray[np.float64]:
    """``corners_px`` (clockwise on screen) re-ordered to correspond to ``reference_px``.

    Same orientation as the reference, then the cyclic shift that minimises the summed corner distances
    with both sets centred: centring makes the choice depend on the shape's rotation only, so a reference
    far from the current view (e.g. the desired corners at start-up) still gives the right order as long
    as the in-plane rotation between them is below 45°.
    """
    if signed_area(reference_px) < 0.0:
        corners_px = corners_px[::-1]
    centred = corners_px - corners_px.mean(axis=0)
    centred_ref = reference_px - reference_px.mean(axis=0)
    cost = np.linalg.norm(centred[SHIFTS] - centred_ref, axis=2).sum(axis=1)  # one row per cyclic shift
    return corners_px[SHIFTS[int(np.argmin(cost))]]


def _canonical_order(corners_px: NDArray[np.float64]) -> NDArray[np.float64]:
    """Clockwise on screen, starting from the corner nearest the image's top-left (smallest u + v)."""
    return corners_px[SHIFTS[int(np.argmin(corners_px.sum(axis=1)))]]
