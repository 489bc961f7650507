"""Image degradation for robustness tests and noisy rendered runs: optics blur, then sensor noise.

Not part of the corner detector: it models the camera that takes the image, and applies to any image.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray


def corrupt(
    image: NDArray[np.uint8], noise_std_grey: float, blur_sigma_px: float, rng: np.random.Generator
) -> NDArray[np.uint8]:
    """A degraded copy for robustness tests: Gaussian blur of σ ``blur_sigma_px`` (optics, applied first),
    then additive Gaussian noise of σ ``noise_std_grey`` grey levels (sensor), clipped to uint8."""
    if noise_std_grey < 0.0 or blur_sigma_px < 0.0:
        raise ValueError(f"noise_std_grey and blur_sigma_px must be >= 0, got {noise_std_grey}, {blur_sigma_px}")
    out = image.astype(np.float64)
    if blur_sigma_px > 0.0:
        out = np.asarray(cv2.GaussianBlur(out, (0, 0), blur_sigma_px), dtype=np.float64)
    if noise_std_grey > 0.0:
        out = out + rng.normal(0.0, noise_std_grey, size=out.shape)
    return np.clip(np.rint(out), 0, 255).astype(np.uint8)
