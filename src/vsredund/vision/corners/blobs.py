"""Steps 1–2 of the detector: the grey image, its contrast check, and the outer contours of its dark blobs.

Both steps read a lightly blurred copy (:func:`blur`), so that sensor noise neither passes for contrast nor
breaks the binarisation; the sub-pixel stage (:mod:`.refine`) reads the unblurred grey levels.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from vsredund.vision.corners.types import CornerDetectorParams, DetectionFailure


def check_image(image: NDArray[np.uint8]) -> None:
    """A uint8 H×W, H×W×1, H×W×3 (RGB, MuJoCo's order) or H×W×4 image, or a ValueError."""
    if image.dtype != np.uint8 or image.ndim not in (2, 3) or image.size == 0:
        raise ValueError(f"image must be a non-empty uint8 H×W or H×W×C array, got {image.dtype} {image.shape}")
    if image.ndim == 3 and image.shape[2] not in (1, 3, 4):
        raise ValueError(f"image must have 1, 3 or 4 channels, got {image.shape[2]}")


def grey_levels(image: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """A uint8 grey view (or converted copy) of an image that passed :func:`check_image`."""
    if image.ndim == 2:
        return image
    channels = image.shape[2]
    if channels == 1:
        return image[:, :, 0]
    code = cv2.COLOR_RGB2GRAY if channels == 3 else cv2.COLOR_RGBA2GRAY
    return np.asarray(cv2.cvtColor(image, code), dtype=np.uint8)


def blur(grey: NDArray[np.uint8]) -> NDArray[np.uint8]:
    # 5×5 Gaussian: divides white noise by about 4 for the contrast check and the binarisation, while the
    # sub-pixel stage reads the unblurred image.
    return np.asarray(cv2.GaussianBlur(grey, (5, 5), 0), dtype=np.uint8)


def _robust_extremes(blurred: NDArray[np.uint8]) -> tuple[int, int]:
    """The second lowest and second highest grey levels over every second row and column: extremes that
    ignore one outlier (about four image pixels, the image being blurred) at each end yet still see a small
    target, which a percentile would not. Three ``minMaxLoc`` passes, several times cheaper than a histogram."""
    sub = blurred[::2, ::2].copy()  # a copy: the extremes are hidden in place below
    lowest, highest, low_at, high_at = cv2.minMaxLoc(sub)
    sub[low_at[1], low_at[0]] = highest  # hide the lowest pixel: the minimum is now the second lowest
    low = cv2.minMaxLoc(sub)[0]
    sub[low_at[1], low_at[0]] = lowest
    sub[high_at[1], high_at[0]] = lowest  # hide the highest pixel likewise
    high = cv2.minMaxLoc(sub)[1]
    return int(low), int(high)


def contrast_failure(blurred: NDArray[np.uint8], params: CornerDetectorParams) -> DetectionFailure | None:
    """Why a (blurred) image has nothing to detect, or None when it has enough contrast."""
    low, high = _robust_extremes(blurred)
    if high - low >= params.min_contrast_grey:
        return None
    if high < params.dark_grey:
        return DetectionFailure.TOO_DARK
    if low >= params.saturated_grey:
        return DetectionFailure.SATURATED
    return DetectionFailure.NO_TARGET


def threshold_block_px(height_px: int, width_px: int) -> int:
    """The adaptive threshold's window: about an eighth of the *whole* image, odd, also in a crop."""
    return max(15, (min(height_px, width_px) // 8) | 1)


def dark_blobs(
    blurred: NDArray[np.uint8], block_px: int, offset: tuple[int, int], params: CornerDetectorParams
) -> list[NDArray[np.intc]]:
    """The outer contours (image px: ``offset`` is the window's top-left) of the dark blobs of a blurred
    window, noise specks included.

    Local (adaptive) threshold: a pixel is dark when it is clearly below the mean of a ``block_px`` window
    (about an eighth of the image wide). A global threshold (Otsu) splits a shaded background instead of
    isolating the target; the window only has to exceed the edge blur. The interior of a target larger than
    the window comes out hollow, which is harmless: only outer contours are used. Outer means no parent in
    the two-level hierarchy, so a target inside the hole of another blob (a white board on a grey floor,
    whose rim comes out dark) is still one."""
    dark_mask = cv2.adaptiveThreshold(
        blurred, 255, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV, block_px, params.min_contrast_grey / 2.0
    )
    contours, hierarchy = cv2.findContours(dark_mask, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE, offset=offset)
    if hierarchy is None:
        return []
    return [np.asarray(c, dtype=np.intc) for c, links in zip(contours, hierarchy[0], strict=True) if links[3] == -1]


def is_noise(contour: NDArray[np.intc], params: CornerDetectorParams) -> bool:
    # The length test skips noise specks cheaply before any area is computed.
    return contour.shape[0] < 8 or cv2.contourArea(contour) < params.min_blob_area_px2
