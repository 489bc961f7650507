"""Index tables and shape tests of a quadrilateral given as its 4×2 corners (u, v) in pixels, side k running
from corner k to corner k + 1."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from vsredund.vision.corners.types import CornerDetectorParams

# Index of the next and previous corner around the quadrilateral (cheaper than np.roll on 4 rows).
NEXT = np.array([1, 2, 3, 0])
PREV = np.array([3, 0, 1, 2])
# Row k: the corner indices of the cyclic shift by k, i.e. np.roll(corners, -k) as one gather.
SHIFTS = (np.arange(4)[None, :] + np.arange(4)[:, None]) % 4


def signed_area(quad: NDArray[np.float64]) -> float:
    """Shoelace area of a quadrilateral in (u, v); positive means clockwise on screen (v points down)."""
    u, v = quad[:, 0], quad[:, 1]
    return 0.5 * float(np.dot(u, v[NEXT]) - np.dot(u[NEXT], v))


def is_square_like(quad: NDArray[np.float64], params: CornerDetectorParams) -> bool:
    """A convex quadrilateral whose sides are not too unequal (a square under moderate perspective)."""
    side_vec = quad[NEXT] - quad
    following = side_vec[NEXT]
    cross = side_vec[:, 0] * following[:, 1] - side_vec[:, 1] * following[:, 0]
    side_len = np.hypot(side_vec[:, 0], side_vec[:, 1])
    return bool(cross.min() > 0.0 and side_len.min() >= params.min_side_ratio * side_len.max())
