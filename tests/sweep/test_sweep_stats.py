"""The report's statistics against numbers computed by hand."""

from __future__ import annotations

import math

import pytest

from vsredund.sweep.stats import binomial_two_sided, mcnemar_exact, sign_test, wilson_interval


def test_wilson_interval_by_hand():
    # 8 of 10, z = 1.96: centre (0.8 + 1.9208/10) / 1.38415 = 0.71674, half-width
    # 1.95996 / 1.38415 * sqrt(0.016 + 0.0096037) = 0.22658 -> [0.4902, 0.9433] (the textbook value)
    low, high = wilson_interval(8, 10)
    assert low == pytest.approx(0.4902, abs=1e-4)
    assert high == pytest.approx(0.9433, abs=1e-4)
    # 0 of 20: the lower end is exactly 0, the upper z²/(n + z²) = 3.8415 / 23.8415 = 0.16113
    low, high = wilson_interval(0, 20)
    assert low == 0.0
    z2 = 1.959963984540054**2  # the 97.5 % normal quantile, squared
    assert high == pytest.approx(z2 / (20 + z2), abs=1e-12)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_mcnemar_exact_by_hand():
    # 1 vs 6 discordant pairs: 2 * (C(7,0) + C(7,1)) / 2^7 = 2 * 8 / 128
    assert mcnemar_exact(1, 6) == 0.125
    assert mcnemar_exact(6, 1) == 0.125
    assert mcnemar_exact(0, 5) == 2 / 32
    assert mcnemar_exact(3, 3) == 1.0  # capped: both tails together exceed 1
    assert mcnemar_exact(0, 0) == 1.0  # no discordant pair: no evidence
    # 2 vs 10: 2 * (1 + 12 + 66) / 4096
    assert mcnemar_exact(2, 10) == pytest.approx(158 / 4096)


def test_sign_test_ignores_ties():
    assert sign_test([0.5, -0.1, 0.0, 2.0, 0.0]) == (2, 1, 1.0)
    positive, negative, p = sign_test([1.0] * 10)
    assert (positive, negative) == (10, 0)
    assert p == 2 / 1024
    assert binomial_two_sided(5, 10) == 1.0
    with pytest.raises(ValueError, match="0 <= k <= n"):
        binomial_two_sided(11, 10)
    assert math.isclose(binomial_two_sided(1, 4), 2 * 5 / 16)
