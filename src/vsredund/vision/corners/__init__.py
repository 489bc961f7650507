"""Sub-pixel corners of the black square target on a white background, and their frame-to-frame order.

Pipeline (OpenCV + numpy, no per-pixel Python loop), one module per stage:

1. grey level and a contrast check on a lightly blurred copy (the blur keeps sensor noise from passing
   for contrast): an image without usable contrast is reported as too dark, saturated or empty
   (:mod:`.blobs`);
2. adaptive (local-mean) binarisation of the blurred image, so that a lighting gradient is tolerated,
   and the outer contours of the dark blobs (:mod:`.blobs`);
3. per blob: a coarse polygon (``approxPolyDP``) that must be a convex quadrilateral of sensible shape,
   clear of the image border (:mod:`.candidate`, shape tests in :mod:`.quad`);
4. sub-pixel refinement on the *unblurred* grey image: one straight line fitted per side to the edge points
   of grey-level profiles across it, adjacent lines intersected, in two passes (:mod:`.refine`);
5. correspondence: the corners are ordered like a reference (the previous frame's corners) by the
   cyclic shift that best matches it, keeping the orientation — never re-sorted by image position, so
   the order survives any in-plane rotation made in small steps (:mod:`.choice`).

:func:`detect_square_corners` (:mod:`.detect`) runs them on the whole image, or first on a window around a
reference (:mod:`.window`) when its answer provably equals the whole image's; :class:`CornerTracker`
(:mod:`.track`) feeds each frame the last good corners as reference. Parameters and results:
:mod:`.types`.

Pixel convention: :mod:`vsredund.vision.camera` (centre of row i, column j at (u, v) = (j, i)).
"""

from vsredund.vision.corners.detect import detect_square_corners
from vsredund.vision.corners.track import CornerTracker
from vsredund.vision.corners.types import CornerDetection, CornerDetectorParams, DetectionFailure

__all__ = [
    "CornerDetection",
    "CornerDetectorParams",
    "CornerTracker",
    "DetectionFailure",
    "detect_square_corners",
]
