"""Step 4 of the detector: a coarse quadrilateral made sub-pixel from the unblurred grey levels.

Along each side's normal, the edge position is where the grey-level profile, normalised between its own dark
and bright ends, integrates to its bright part (the "area" form of the 50 % crossing: unbiased on a step, and
unchanged by a symmetric blur); one straight line is fitted per side with outliers dropped, and adjacent
lines are intersected. Two passes: the second samples along the normals of the refined sides. On
non-antialiased renders this averages the rasterisation staircase along each side, where
``cv2.cornerSubPix`` only sees a window.

Sides are given clockwise on screen, side k from corner k to k + 1 (see :mod:`.quad`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from vsredund.vision.corners.quad import NEXT, PREV, is_square_like
from vsredund.vision.corners.types import CornerDetectorParams

_TURN_CLOCKWISE = np.array([1.0, -1.0])  # (t_u, t_v) reversed and times this: (t_v, −t_u)
_PROFILE_STEP_PX = 0.5  # sampling step along each profile (bilinear interpolation in between)
# Profiles per side in the two refinement passes: the first only improves the coarse polygon; the second's
# count is enough to average the rasterisation staircase, more only costs time.
_COARSE_PASS_PROFILES = 24
_FINE_PASS_PROFILES = 96
_LEVEL_SAMPLES = 2  # samples at each end of a profile that estimate its local dark and bright levels


def patch_margin_px(params: CornerDetectorParams) -> int:
    """How far beyond a blob's pixels its refinement reads: a profile's half-length, plus the coarse
    polygon's error and the refined corners' overshoot at an acute tip (a few px), with room to spare."""
    return math.ceil(params.profile_half_length_px) + 6


@dataclass(frozen=True)
class RefinedQuad:
    corners_px: NDArray[np.float64]  # clockwise on screen, sub-pixel
    edge_rms_px: float  # RMS distance of the inlier edge points to their side lines


def refine_quad(
    patch: NDArray[np.float32], origin_px: NDArray[np.float64], quad: NDArray[np.float64], params: CornerDetectorParams
) -> RefinedQuad | None:
    """The sub-pixel corners of ``quad`` (image px, clockwise on screen) read in ``patch`` (float grey levels
    whose top-left pixel is at ``origin_px``), or None when its sides are not clean straight edges (too short
    for profiles, broken by outliers, no longer a square-like quadrilateral): an occluded target."""
    # Coarse polygon → refined lines (few profiles) → re-sampled along the refined normals (all profiles).
    coarse = _refine_pass(patch, origin_px, quad, _COARSE_PASS_PROFILES, params)
    if coarse is None:
        return None
    fine = _refine_pass(patch, origin_px, coarse[0], _FINE_PASS_PROFILES, params)
    if fine is None:
        return None
    corners, lines = fine
    if lines.outlier_fraction > params.max_outlier_fraction:
        return None
    return RefinedQuad(corners_px=corners, edge_rms_px=lines.edge_rms_px)


def _refine_pass(
    patch: NDArray[np.float32],
    origin_px: NDArray[np.float64],
    quad: NDArray[np.float64],
    max_profiles: int,
    params: CornerDetectorParams,
) -> tuple[NDArray[np.float64], _SideLines] | None:
    """One pass: the corners where the refined sides of ``quad`` meet, and those sides; None when a side
    could not be refined or the corners are no longer a square-like quadrilateral."""
    lines = _refine_sides(patch, origin_px, quad, max_profiles, params)
    if lines is None:
        return None
    corners = _intersect_sides(lines.normals, lines.offsets_px)
    if corners is None or not is_square_like(corners, params):
        return None
    return corners, lines


@dataclass(frozen=True)
class _SideLines:
    """The 4 sides as lines n·p = d in image px, with the quality of their fit."""

    normals: NDArray[np.float64]  # 4×2 unit outward normals
    offsets_px: NDArray[np.float64]  # (4,) d
    edge_rms_px: float  # RMS of the inlier edge points to their lines
    outlier_fraction: float  # worst side's fraction of profiles that are not inliers


@dataclass(frozen=True)
class _ProfileGrid:
    """Where the profiles of one pass sit: per side k, sample s of profile p is at
    first[k] + p·spacing[k]·tangent[k] + s·step·normal[k] (patch px), from inside (−R) to outside (+R)."""

    tangent: NDArray[np.float64]  # 4×2 unit, along each side
    normal: NDArray[np.float64]  # 4×2 unit, outward
    first: NDArray[np.float64]  # 4×2 patch px, sample 0 of profile 0
    spacing: NDArray[np.float64]  # (4,) px between profiles
    n_profiles: int  # per side, the same on all four
    n_samples: int  # per profile


def _refine_sides(
    patch: NDArray[np.float32],
    origin_px: NDArray[np.float64],
    quad: NDArray[np.float64],
    max_profiles: int,
    params: CornerDetectorParams,
) -> _SideLines | None:
    """Sub-pixel lines of the 4 sides of ``quad`` from at most ``max_profiles`` profiles per side, or None
    when a side has too few usable profiles."""
    R = params.profile_half_length_px
    grid = _profile_grid(quad, origin_px, max_profiles, R)
    if grid is None:
        return None
    edge_offset, usable_point = _edge_offsets(_sample_profiles(patch, grid), R, params)
    fit = _fit_side_lines(edge_offset, usable_point, grid.spacing, params)
    if fit is None:
        return None
    tilt, intercept, residual, weight = fit
    inlier_count = weight.sum(axis=1)
    if inlier_count.min() < 3:
        return None
    # Back to the image: the line runs through the first profile's edge point along t + tilt·n, so its unit
    # normal is (n − tilt·t)/√(1 + tilt²), still outward.
    tangent, normal = grid.tangent, grid.normal
    fit_normal = (normal - tilt[:, None] * tangent) / np.sqrt(1.0 + tilt * tilt)[:, None]
    through = grid.first + origin_px + (R - 0.5 * _PROFILE_STEP_PX + intercept)[:, None] * normal
    return _SideLines(
        normals=fit_normal,
        offsets_px=(fit_normal * through).sum(axis=1),
        edge_rms_px=float(np.sqrt((weight * residual * residual).sum() / weight.sum())),
        outlier_fraction=float(1.0 - inlier_count.min() / grid.n_profiles),
    )


def _profile_grid(
    quad: NDArray[np.float64], origin_px: NDArray[np.float64], max_profiles: int, R: float
) -> _ProfileGrid | None:
    """The profiles across the sides of ``quad`` (image px) in a patch whose top-left pixel is at
    ``origin_px``, or None when a side leaves less than 2 px between its corner margins."""
    side_vec = quad[NEXT] - quad
    side_len = np.hypot(side_vec[:, 0], side_vec[:, 1])
    tangent = side_vec / side_len[:, None]
    # Clockwise on screen with v down: the outward normal is the tangent turned by −90° on screen.
    normal = tangent[:, ::-1] * _TURN_CLOCKWISE

    # Keep profiles away from the corners: near an acute corner the inner half of a profile would cross
    # the adjacent side. Interior angle at each corner from the two tangents meeting there.
    interior = np.arccos(np.minimum(np.maximum(-(tangent * tangent[PREV]).sum(axis=1), -1.0), 1.0))
    corner_margin = R / np.tan(np.minimum(np.maximum(interior, 0.2), np.pi / 2)) + 1.5  # px, +1.5: coarse error
    usable = side_len - corner_margin - corner_margin[NEXT]
    if usable.min() < 2.0:
        return None
    # The same number of profiles P on every side, about 1 px apart on the longest, so that the pass is one
    # 4 × P × S batch (side, profile, sample) with plain axis reductions; shorter sides get denser profiles,
    # which costs a few samples and biases nothing.
    n_profiles = max(3, min(max_profiles, int(usable.max())))
    spacing = usable / n_profiles  # px between profiles, per side
    # Profiles start half a spacing from the corner margin and samples sit on their midpoints from −R to +R.
    first = quad - origin_px + (corner_margin + 0.5 * spacing)[:, None] * tangent
    first += (0.5 * _PROFILE_STEP_PX - R) * normal
    return _ProfileGrid(tangent, normal, first, spacing, n_profiles, round(2 * R / _PROFILE_STEP_PX))


def _sample_profiles(patch: NDArray[np.float32], grid: _ProfileGrid) -> NDArray[np.float32]:
    """The grey levels of every profile, 4 × P × S (side, profile, sample).

    A sample's position is an affine map of (sample, profile), so each side's profiles are one warpAffine of
    the patch: bilinear like remap, without building the 4 × P × S × 2 grid of positions."""
    affine = np.empty((4, 2, 3))  # per side: columns are the steps per sample, per profile, and the start
    affine[:, :, 0] = _PROFILE_STEP_PX * grid.normal
    affine[:, :, 1] = grid.spacing[:, None] * grid.tangent
    affine[:, :, 2] = grid.first
    profile = np.empty((4, grid.n_profiles, grid.n_samples), dtype=np.float32)
    for k in range(4):
        profile[k] = cv2.warpAffine(
            patch,
            affine[k],
            (grid.n_samples, grid.n_profiles),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )
    return profile


def _edge_offsets(
    profile: NDArray[np.float32], R: float, params: CornerDetectorParams
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Per profile (4×P): the edge's offset along the normal from the coarse side [px], and whether the
    profile is usable (a clear dark-to-bright step, its edge inside the profile)."""
    n_samples = profile.shape[2]
    dark = profile[..., :_LEVEL_SAMPLES].sum(axis=2) / _LEVEL_SAMPLES
    bright = profile[..., -_LEVEL_SAMPLES:].sum(axis=2) / _LEVEL_SAMPLES
    contrast = bright - dark
    # A profile without a clear dark-to-bright step (occluder, another object) carries no edge.
    has_step = contrast > 0.5 * params.min_contrast_grey
    # With level = (profile − dark) / contrast, unclipped so that noise averages out instead of biasing:
    # ∫ level ds over [−R, R] = R − edge offset.
    level_sum = (profile.sum(axis=2) - n_samples * dark) / np.where(has_step, contrast, 1.0)
    edge_offset = (R - _PROFILE_STEP_PX * level_sum).astype(np.float64)
    return edge_offset, has_step & (np.abs(edge_offset) < R)


def _fit_side_lines(
    edge_offset: NDArray[np.float64],
    usable_point: NDArray[np.bool_],
    spacing: NDArray[np.float64],
    params: CornerDetectorParams,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    """Per side, the line of its edge offsets against the profile index, fitted, its outliers dropped, and
    refitted: (tilt [px/px, against the coarse side], intercept [px], residual square to the line of every
    point [px], final inlier weights), or None when a side has fewer than 3 points to fit."""
    index = np.arange(edge_offset.shape[1], dtype=np.float64)
    weight = usable_point.astype(np.float64)
    for _ in range(2):  # fit, drop the points off their line, refit
        if weight.sum(axis=1).min() < 3:
            return None
        slope, intercept, residual = _fit_offsets(index, edge_offset, weight)
        # Slope of the edge against the coarse side (px/px); residuals measured square to the fitted line.
        tilt = slope / spacing
        residual *= (1.0 / np.sqrt(1.0 + tilt * tilt))[:, None]
        inlier = (usable_point & (np.abs(residual) <= params.outlier_distance_px)).astype(np.float64)
        if np.array_equal(inlier, weight):  # nothing dropped (the usual clean side): the refit is this fit
            break
        weight = inlier
    return tilt, intercept, residual, weight


def _fit_offsets(
    index: NDArray[np.float64], offset: NDArray[np.float64], weight: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per side (row), the weighted least-squares line offset = intercept + slope·index over the profile
    indices; returns (slope [px per profile], intercept [px], vertical residual of every point [px]).

    The profiles sit at known positions along the side and measure only across it, so all the error is in
    the offset: an ordinary regression is the right fit, and needs no eigen solver. The raw moments are
    exact enough here (at most 96 profiles)."""
    total = weight.sum(axis=1)
    s_index = weight @ index
    s_index2 = weight @ (index * index)
    weighted_offset = weight * offset
    s_offset = weighted_offset.sum(axis=1)
    s_cross = weighted_offset @ index
    slope = (total * s_cross - s_index * s_offset) / (total * s_index2 - s_index * s_index)
    intercept = (s_offset - slope * s_index) / total
    return slope, intercept, offset - intercept[:, None] - slope[:, None] * index


def _intersect_sides(normals: NDArray[np.float64], d: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """Corner k is where side k − 1 meets side k (Cramer's rule on the four 2×2 systems at once); None if
    two adjacent sides are (nearly) parallel."""
    prev_n, prev_d = normals[PREV], d[PREV]
    det = prev_n[:, 0] * normals[:, 1] - prev_n[:, 1] * normals[:, 0]
    if np.abs(det).min() < 1e-6:
        return None
    u = (prev_d * normals[:, 1] - d * prev_n[:, 1]) / det
    v = (prev_n[:, 0] * d - normals[:, 0] * prev_d) / det
    return np.column_stack((u, v))
