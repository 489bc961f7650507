"""Interior values of λ̄ (eq 25, 26) and β (eq 30), and the ends λ̄ ∈ {0, 1} of eq 24 and 27, by hand.

At the midpoint ‖e‖ = (e0 + e1)/2 the exponent of eq 26 is −12·½ + 6 = 0, so λ = ½; λ0 = 1/(1 + e⁶) and
λ1 = 1/(1 + e⁻⁶) = 1 − λ0, hence λ̄ = (½ − λ0)/(1 − 2λ0) = ½ exactly, and β = 1 − ½ + ‖e‖·½.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vsredund.control import (
    ControllerConfig,
    GainSchedule,
    RedundancyController,
    adaptive_gain_factor,
    blend_law,
    scheduled_gain,
    switch_weight,
    switched_projector,
)

THRESHOLDS = [(0.1, 0.3), (0.0, 0.05), (0.2, 1.4)]


@pytest.mark.parametrize(("e0", "e1"), THRESHOLDS)
def test_switch_weight_is_one_half_at_the_midpoint(e0, e1):
    """Kills: a wrong slope (−12) or offset (+6) in eq 26, the midpoint of the sigmoid moved."""
    assert switch_weight((e0 + e1) / 2, e0, e1) == pytest.approx(0.5, abs=1e-12)


@pytest.mark.parametrize(("e0", "e1"), THRESHOLDS)
def test_switch_weight_at_a_quarter_of_the_interval(e0, e1):
    """‖e‖ = e0 + (e1 − e0)/4: exponent −3 + 6 = 3, λ = 1/(1 + e³), then eq 25's rescaling.

    Kills: λ̄ = λ without the rescaling by λ0, λ1 (0.0474 instead of 0.0452); λ0 and λ1 swapped."""
    lam0, lam1 = 1 / (1 + math.exp(6)), 1 / (1 + math.exp(-6))
    expected = (1 / (1 + math.exp(3)) - lam0) / (lam1 - lam0)
    assert switch_weight(e0 + (e1 - e0) / 4, e0, e1) == pytest.approx(expected, rel=1e-12)


def test_beta_at_the_midpoint():
    """e0 = 0.1, e1 = 0.3, ‖e‖ = 0.2: λ̄ = ½, β = 1 − ½ + 0.2·½ = 0.6 (eq 30), λ = λ0 β = 0.3 for λ0 = 0.5.

    Kills: β using λ̄² between e0 and e1 (0.8), β = ‖e‖λ̄ without 1 − λ̄ (0.1), λ̄ and 1 − λ̄ swapped (0.6 is
    symmetric here, so the quarter point below covers that), the β schedule reading the weight as 1."""
    assert adaptive_gain_factor(0.2, 0.5) == pytest.approx(0.6, rel=1e-15)
    assert scheduled_gain(GainSchedule.BETA, 0.5, 0.2, 0.5) == pytest.approx(0.3, rel=1e-15)
    # the whole chain in the controller: ‖e‖ = 0.2 ⇒ λ̄ = ½ ⇒ β = 0.6 ⇒ λ = 0.3
    e = np.array([0.12, -0.16, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])  # ‖e‖ = 0.2
    J = np.vstack([np.eye(6), np.zeros((2, 6))])
    cfg = ControllerConfig(law="classic", projector="switched", gain=0.5, gain_schedule="beta", e0=0.1, e1=0.3)
    step = RedundancyController(cfg).compute(e, J)
    assert step.switch_weight == pytest.approx(0.5, abs=1e-12)
    assert step.gain == pytest.approx(0.3, rel=1e-12)
    np.testing.assert_allclose(step.qdot_main, -0.3 * e[:6], rtol=1e-12)


def test_beta_at_a_quarter_of_the_interval():
    """‖e‖ = 0.15 with e0 = 0.1, e1 = 0.3: β = 1 − λ̄ + 0.15 λ̄ with λ̄ from eq 25/26 by hand.

    Kills: β = λ̄ + ‖e‖(1 − λ̄) (the weights swapped)."""
    lam0, lam1 = 1 / (1 + math.exp(6)), 1 / (1 + math.exp(-6))
    w = (1 / (1 + math.exp(3)) - lam0) / (lam1 - lam0)
    assert adaptive_gain_factor(0.15, w) == pytest.approx(1 - w + 0.15 * w, rel=1e-15)
    assert scheduled_gain(GainSchedule.ERROR_NORM, 0.5, 0.15, w) == pytest.approx(0.075, rel=1e-15)


A = np.array([4.0, 0.0, -8.0])
B = np.array([0.0, 4.0, 8.0])
P_A = np.diag([1.0, 0.0, 1.0])
P_B = np.array([[0.5, 0.5, 0.0], [0.5, 0.5, 0.0], [0.0, 0.0, 0.0]])


def test_blend_law_ends_and_interior():
    """q̇_λ = λ̄ q̇_‖e‖ + (1 − λ̄) q̇_e (eq 27): q̇_‖e‖ at λ̄ = 1, q̇_e at 0, ¼A + ¾B at ¼.

    Kills: the two branches at λ̄ ∈ {0, 1} returning the other law; the weights swapped in the interior."""
    np.testing.assert_array_equal(blend_law(1.0, A, B), A)
    np.testing.assert_array_equal(blend_law(0.0, A, B), B)
    np.testing.assert_array_equal(blend_law(0.25, A, B), [1.0, 3.0, 4.0])


def test_switched_projector_ends_and_interior():
    """P_λ = λ̄ P_‖e‖ + (1 − λ̄) P_e (eq 24): P_‖e‖ at λ̄ = 1, P_e at 0, ¼P_A + ¾P_B at ¼.

    Kills: the two branches at λ̄ ∈ {0, 1} returning the other projector; the weights swapped."""
    np.testing.assert_array_equal(switched_projector(1.0, P_A, P_B), P_A)
    np.testing.assert_array_equal(switched_projector(0.0, P_A, P_B), P_B)
    expected = np.array([[0.625, 0.375, 0.0], [0.375, 0.375, 0.0], [0.0, 0.0, 0.25]])
    np.testing.assert_array_equal(switched_projector(0.25, P_A, P_B), expected)
