"""What the corner detector is told (its thresholds) and what it answers (corners, or why there are none)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray


class DetectionFailure(StrEnum):
    """Why no corners were returned (a str, so it compares equal to, and logs as, its message)."""

    NO_TARGET = "no target"
    TOO_SMALL = "target too small"
    AT_BORDER = "target touches the image border"
    OCCLUDED = "occluded"
    AMBIGUOUS = "ambiguous: several square-like candidates"
    TOO_DARK = "image too dark"
    SATURATED = "image saturated"
    JUMPED = "target jumped: a different square?"


@dataclass(frozen=True)
class CornerDetectorParams:
    """Thresholds of the detector; the defaults suit a black square on white at 320×240 to 640×480."""

    # Robust dark-to-bright spread (grey levels, blurred image) below which there is nothing to detect.
    min_contrast_grey: float = 40.0
    # With no contrast, an image whose brightest pixels are below this (grey levels) is "too dark", and
    # one whose darkest pixels are at least ``saturated_grey`` is "saturated"; otherwise it has no target.
    dark_grey: float = 128.0
    saturated_grey: float = 250.0
    # Shortest usable side (px): the refinement needs room for its profiles between the two corners.
    min_side_px: float = 12.0
    # Dark blobs smaller than this (px²) are noise, not a "too small" target.
    min_blob_area_px2: float = 9.0
    # approxPolyDP tolerance as a fraction of the contour perimeter (ArUco uses 0.03 too).
    polygon_epsilon_fraction: float = 0.03
    # Shortest/longest side ratio below which a quadrilateral is too foreshortened to be the target.
    min_side_ratio: float = 0.2
    # Half-length (px) of the grey-level profiles across each side; covers coarse error and mild blur.
    profile_half_length_px: float = 3.5
    # An edge point farther than this (px) from its side's line is an outlier (occluder, distractor).
    outlier_distance_px: float = 1.0
    # A side with more outliers than this fraction of its edge points is occluded.
    max_outlier_fraction: float = 0.15
    # With several candidates, the nearest to the reference is kept only if it is at most this fraction of
    # the second nearest's distance; otherwise the detection is ambiguous.
    ambiguity_ratio: float = 0.5
    # With a reference, search a window first: the reference's bounding box grown on every side by the
    # larger of these (px, and fraction of the box's larger extent). Its answer is kept only if the target
    # moved less than half the margin since the reference (a few px a frame in a servo loop at 25 Hz).
    use_roi: bool = True
    roi_margin_px: float = 24.0
    roi_margin_fraction: float = 0.25


@dataclass(frozen=True)
class CornerDetection:
    """Result of one detection.

    ``corners_px`` is 4×2 (u, v) in pixels, in the order of the reference corners when one was given
    (otherwise clockwise on screen from the corner with the smallest u + v); all NaN when ``ok`` is False.
    ``edge_rms_px`` is the RMS distance of the sub-pixel edge points to their fitted side lines (inliers),
    a quality measure (0.2–0.3 px on a clean non-antialiased render, the staircase; inf when not ok). ``reason`` is None
    when ok, else the :class:`DetectionFailure`.
    """

    ok: bool
    corners_px: NDArray[np.float64]
    edge_rms_px: float
    reason: DetectionFailure | None


_NAN_CORNERS = np.full((4, 2), np.nan)


def failed_detection(reason: DetectionFailure) -> CornerDetection:
    """The ``ok=False`` answer for ``reason`` (its own NaN corners: a caller may write into them)."""
    return CornerDetection(ok=False, corners_px=_NAN_CORNERS.copy(), edge_rms_px=float("inf"), reason=reason)
