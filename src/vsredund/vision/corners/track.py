"""Frame-to-frame tracking of the square's corners: their order kept, and a jump to another square refused."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vsredund.vision.corners.detect import detect_square_corners
from vsredund.vision.corners.types import CornerDetection, CornerDetectorParams, DetectionFailure, failed_detection


class CornerTracker:
    """Keeps the corner order from frame to frame: each detection is ordered like the last good one.

    Initialise with the corners expected in the first frame in the target's corner order — ideally the
    analytic projection of the initial pose; the desired corners also work when the initial in-plane
    rotation from them is under 45°. A failed detection leaves the tracked corners unchanged.

    After the first good frame the target cannot jump: a detection whose corners moved by more than
    ``max(min_jump_px, max_jump_fraction × the tracked square's size)`` is refused (``JUMPED``). A servo moves
    the image by a few pixels a frame; a larger jump means the detector latched onto another square-like
    blob (the target occluded, a distractor in view), and servoing on it would send a wrong command.
    """

    def __init__(
        self,
        reference_corners_px: ArrayLike,
        params: CornerDetectorParams | None = None,
        *,
        max_jump_fraction: float = 0.5,
        min_jump_px: float = 10.0,
    ) -> None:
        reference = np.asarray(reference_corners_px, dtype=np.float64)
        if reference.shape != (4, 2) or not np.all(np.isfinite(reference)):
            raise ValueError(f"reference_corners_px must be a finite (4, 2) array, got {reference.shape}")
        if not (max_jump_fraction > 0.0 and min_jump_px > 0.0):
            raise ValueError(f"max_jump_fraction and min_jump_px must be > 0, got {max_jump_fraction}, {min_jump_px}")
        self._corners_px = reference.copy()
        self._params = params
        self._tracking = False  # False until the first good frame: the reference is only a guess
        self.max_jump_fraction = max_jump_fraction
        self.min_jump_px = min_jump_px

    @property
    def corners_px(self) -> NDArray[np.float64]:
        """The last successfully tracked corners (or the initial reference), 4×2 pixels."""
        return self._corners_px.copy()

    def update(self, image: NDArray[np.uint8]) -> CornerDetection:
        """Detect in ``image``, ordered like the tracked corners, and track the result when it is ok."""
        detection = detect_square_corners(image, self._corners_px, self._params)
        if not detection.ok:
            return detection
        if self._tracking and self._jumped(detection.corners_px):
            return failed_detection(DetectionFailure.JUMPED)
        self._corners_px = detection.corners_px.copy()
        self._tracking = True
        return detection

    def _jumped(self, corners_px: NDArray[np.float64]) -> bool:
        """Whether a corner moved farther from the tracked ones than a servo can move it in one frame."""
        size_px = float(np.ptp(self._corners_px, axis=0).max())
        jump_px = float(np.linalg.norm(corners_px - self._corners_px, axis=1).max())
        return jump_px > max(self.min_jump_px, self.max_jump_fraction * size_px)
