"""λ̄ (eq 25, 26) and β (eq 30): end values, monotonicity, continuity (a Lipschitz bound)."""

from __future__ import annotations

import math

from hypothesis import given
from hypothesis import strategies as st

from vsredund.control import adaptive_gain_factor, sigmoid, switch_weight
from vsredund.control.gains import GainSchedule, scheduled_gain

thresholds = st.tuples(st.floats(0.0, 1.0), st.floats(0.01, 1.0)).map(lambda t: (t[0], t[0] + t[1]))


@given(thresholds)
def test_end_values(th):
    e0, e1 = th
    assert switch_weight(e0, e0, e1) == 0.0
    assert math.isclose(switch_weight(e1, e0, e1), 1.0, abs_tol=1e-12)
    assert switch_weight(e0 - 1e-9, e0, e1) == 0.0 or e0 == 0.0
    assert switch_weight(e1 + 1e-9, e0, e1) == 1.0
    assert math.isclose(sigmoid(e0, e0, e1), 1.0 / (1.0 + math.exp(6.0)))


@given(thresholds, st.floats(0.0, 3.0), st.floats(0.0, 1e-3))
def test_switch_weight_is_monotone_and_lipschitz(th, x, h):
    e0, e1 = th
    a, b = switch_weight(x, e0, e1), switch_weight(x + h, e0, e1)
    assert 0.0 <= a <= 1.0
    assert b >= a - 1e-15
    # max slope of the rescaled sigmoid: 12/(e1−e0) · ¼ / (λ1 − λ0)
    lipschitz = 3.0 / (e1 - e0) / (1.0 - 2.0 / (1.0 + math.exp(6.0)))
    assert b - a <= lipschitz * h + 1e-12


@given(thresholds, st.floats(0.0, 3.0), st.floats(0.0, 1e-3))
def test_beta_is_continuous_and_switches_to_one(th, x, h):
    e0, e1 = th

    def beta(v):
        return adaptive_gain_factor(v, switch_weight(v, e0, e1))

    assert abs(beta(x + h) - beta(x)) <= (1.0 + 3.5 / (e1 - e0) * (1.0 + x + h)) * h + 1e-12
    assert beta(e0 * 0.5) == 1.0
    assert math.isclose(beta(e1 + 1.0), e1 + 1.0)


def test_gain_schedules():
    assert scheduled_gain(GainSchedule.CONSTANT, 0.5, 0.3, 1.0) == 0.5
    assert scheduled_gain(GainSchedule.ERROR_NORM, 0.5, 0.3, 1.0) == 0.5 * 0.3
    assert scheduled_gain(GainSchedule.BETA, 0.5, 0.3, 1.0) == 0.5 * 0.3
    assert scheduled_gain(GainSchedule.BETA, 0.5, 0.05, 0.0) == 0.5
