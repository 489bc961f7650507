"""The degenerate test of the norm task (e = 0 or e ∈ Ker(Jᵀ)): ‖Jᵀe‖ ≤ 1e-8·‖J‖_F·‖e‖, scale-free.

e is built with a known cosine c = ‖Jᵀe‖/(‖J‖_F‖e‖) (control_strategies.error_with_cosine), so the expected
decision is c ≤ 1e-8 without evaluating the code's own inequality. The values on either side are derived
from J's construction: with Jᵀe = ‖e‖ a σ₁ v₁ (a = c‖J‖_F/σ₁),
    P_‖e‖ = I − v₁v₁ᵀ (eq 9),   q̇_‖e‖ = −λ ‖e‖/(a σ₁) v₁ (eq 10),   q̇_e = −λ ‖e‖ a/σ₁ v₁ (eq 2).
"""

from __future__ import annotations

import numpy as np
import pytest
from control_strategies import (
    SHAPES,
    degenerate_cosines,
    error_norms,
    error_with_cosine,
    jacobians,
    known_jacobian,
    regular_cosines,
)
from hypothesis import given, settings
from hypothesis import strategies as st

from vsredund.control import ControllerConfig, RedundancyController, norm_law, norm_projector
from vsredund.control.projectors import norm_denominator

GAIN = 0.5


def _fixed_jacobian(shape, sigma_max):
    # σ = (3, 2, 2, 1, 1, 1[, 1])·σ_max/3: ‖J‖_F/σ₁ = √20/3 (8×6) or √21/3 (8×7), full column rank
    ratios = [1.0, 2 / 3, 2 / 3] + [1 / 3] * (shape[1] - 3)
    return known_jacobian(5, shape, sigma_max, ratios)


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("sigma_max", [1.0, 1e-3, 1e3])
@pytest.mark.parametrize("e_norm", [1.0, 1e-9])
@pytest.mark.parametrize(("cosine", "fallback"), [(1e-6, False), (1e-10, True)])
def test_fallback_by_cosine_not_by_size(shape, sigma_max, e_norm, cosine, fallback):
    """Cosine 1e-6: the norm law and P_‖e‖ are used; cosine 1e-10: both fall back to the classical ones;
    the same at ‖e‖ = 1e-9 and for J scaled by 1e±3.

    Kills: KERNEL_RTOL 1e-3 (1e-6 falls back) or 1e-12 (1e-10 does not); an absolute test that drops the ‖e‖
    factor (‖e‖ = 1e-9 falls back) or the ‖J‖_F factor (σ_max = 1e3 stops falling back); `<` for `<=`
    is not distinguishable here (a cosine exactly at 1e-8 cannot be built exactly)."""
    kj = _fixed_jacobian(shape, sigma_max)
    e = error_with_cosine(kj, cosine, e_norm, seed=3)
    v1, sigma1 = kj.V[:, 0], kj.sigma[0]
    a = cosine * kj.frobenius / sigma1
    n = shape[1]
    P_classic = np.eye(n) - kj.V[:, :n] @ kj.V[:, :n].T  # J has full column rank: P_e = 0
    q_classic = -GAIN * e_norm * a / sigma1 * v1
    if fallback:
        P_expected, q_expected = P_classic, q_classic
    else:
        P_expected, q_expected = np.eye(n) - np.outer(v1, v1), -GAIN * e_norm / (a * sigma1) * v1

    assert norm_denominator(e, kj.J)[2] is fallback
    np.testing.assert_allclose(norm_projector(e, kj.J), P_expected, atol=1e-9)
    # q̇_e is tiny on the fallback side (‖e‖a/σ₁ ≈ 1e-10‖e‖/σ₁): round-off of J⁺ on the kernel part sets atol
    atol = 1e-13 * e_norm / sigma1
    np.testing.assert_allclose(norm_law(GAIN, e, kj.J), q_expected, rtol=1e-6, atol=atol)
    step = RedundancyController(ControllerConfig(law="norm", projector="norm", gain=GAIN)).compute(e, kj.J)
    assert step.degenerate is fallback
    assert (step.law_weight, step.projector_weight) == ((0.0, 0.0) if fallback else (1.0, 1.0))
    np.testing.assert_allclose(step.qdot_main, q_expected, rtol=1e-6, atol=atol)
    np.testing.assert_allclose(step.projector, P_expected, atol=1e-9)


@pytest.mark.parametrize("shape", SHAPES)
def test_zero_error_is_degenerate(shape):
    kj = _fixed_jacobian(shape, 1.0)
    assert norm_denominator(np.zeros(shape[0]), kj.J)[2] is True


@settings(max_examples=150, deadline=None)
@given(
    jacobians(),
    error_norms,
    st.one_of(degenerate_cosines.map(lambda c: (c, True)), regular_cosines.map(lambda c: (c, False))),
    st.integers(0, 2**32 - 1),
)
def test_decision_on_random_tasks_near_the_kernel(kj, e_norm, cosine_and_fallback, seed):
    """Any J of the real shapes (rank-deficient ones too), ‖e‖ from 1e-8 to 1, e at a cosine of 0 or 1e-16
    to 0.1 with range(J), i.e. near Ker(Jᵀ): the decision follows the cosine only. Where the norm task is
    regular, the controller decreases ‖e‖ exactly at rate λ‖e‖ (eq 7: J_‖e‖ q̇_‖e‖ = −λ‖e‖); where it is
    not, it sends q̇_e = −λJ⁺e computed from the construction.

    Kills: KERNEL_RTOL moved by a decade or more either way; a test on ‖Jᵀe‖ or eᵀJJᵀe without the scale."""
    cosine, fallback = cosine_and_fallback
    e = error_with_cosine(kj, cosine, e_norm, seed)
    step = RedundancyController(ControllerConfig(law="norm", projector="norm", gain=GAIN)).compute(e, kj.J)
    assert step.degenerate is fallback
    assert np.all(np.isfinite(step.qdot))
    if fallback:
        # J⁺ of the rounded J moves e's kernel part by ~κ²·ε‖e‖/σ_max (κ = σ_max over the smallest kept σ)
        kappa = kj.sigma[0] / kj.sigma[kj.kept][-1]
        atol = 1e-13 * kappa**2 * e_norm / kj.sigma[0]
        np.testing.assert_allclose(step.qdot_main, -GAIN * kj.pinv() @ e, rtol=1e-6, atol=atol)
    else:
        rate = (e @ kj.J @ step.qdot_main) / e_norm
        np.testing.assert_allclose(rate, -GAIN * e_norm, rtol=1e-6)
