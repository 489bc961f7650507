"""Image degradation: noise of the stated σ in grey levels, and negative parameters refused."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.vision.corrupt import corrupt


def test_corrupt_names_its_units_and_validates():
    image = np.full((20, 20), 128, dtype=np.uint8)
    noisy = corrupt(image, noise_std_grey=10.0, blur_sigma_px=0.0, rng=np.random.default_rng(0))
    assert noisy.dtype == np.uint8 and 7.0 < noisy.astype(float).std() < 13.0
    with pytest.raises(ValueError):
        corrupt(image, noise_std_grey=-1.0, blur_sigma_px=0.0, rng=np.random.default_rng(0))
