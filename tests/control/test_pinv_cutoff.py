"""The pseudo-inverse cut-off (1e-6·σ_max, ViSP's vpServo default) checked against J⁺ built by hand.

Expectations come from the SVD the test constructs, J = U diag(σ) Vᵀ ⇒ J⁺ = V diag(1/σ_i, kept) Uᵀ, never
from the library's own constant.
"""

from __future__ import annotations

import numpy as np
import pytest
from control_strategies import SHAPES, jacobians, known_jacobian
from hypothesis import given, settings

from vsredund.control import ControllerConfig, RedundancyController, classic_law, classic_projector, pinv


@pytest.mark.parametrize("shape", SHAPES)
@pytest.mark.parametrize("sigma_max", [1.0, 1e-3, 1e3])
def test_cutoff_keeps_1e_5_and_drops_1e_7(shape, sigma_max):
    """σ = (1, 1e-5, 1e-7)·σ_max: with the cut-off at 1e-6·σ_max the second is kept, the third dropped.

    Kills: cut-off 1e-8 (keeps 1e-7: a 1e7/σ_max entry appears) or 1e-4 (drops 1e-5: the 1e5/σ_max one
    vanishes); a cut-off absolute instead of relative to σ_max (wrong at σ_max = 1e±3)."""
    k, n = shape
    kj = known_jacobian(11, shape, sigma_max, [1.0, 1e-5, 1e-7] + [0.0] * (min(k, n) - 3))
    U, V = kj.U, kj.V
    expected = (np.outer(V[:, 0], U[:, 0]) + 1e5 * np.outer(V[:, 1], U[:, 1])) / sigma_max
    np.testing.assert_allclose(pinv(kj.J), expected, atol=1e-9 * 1e5 / sigma_max)
    # P_e = I − J⁺J removes exactly the two kept directions (eq 2), rank n − 2
    P_expected = np.eye(n) - np.outer(V[:, 0], V[:, 0]) - np.outer(V[:, 1], V[:, 1])
    np.testing.assert_allclose(classic_projector(kj.J), P_expected, atol=1e-9)
    # the classical law and the controller use the same cut-off: q̇_e = −λ J⁺ e (eq 2)
    e = U @ np.linspace(1.0, 2.0, k)
    qdot_expected = -0.5 * expected @ e
    # norm-wise, not element-wise: an entry of q̇ may be a cancellation of two large terms. The kept singular
    # values span κ = 1e5, so the SVD's round-off is ~κ·eps·‖q̇‖ (×64: any BLAS kernel's summation order)
    atol = 64 * np.finfo(float).eps * 1e5 * np.linalg.norm(qdot_expected)
    np.testing.assert_allclose(classic_law(0.5, e, kj.J), qdot_expected, rtol=0, atol=atol)
    step = RedundancyController(ControllerConfig(law="classic", projector="classic")).compute(e, kj.J)
    np.testing.assert_allclose(step.qdot_main, qdot_expected, rtol=0, atol=atol)
    np.testing.assert_allclose(step.projector, P_expected, atol=1e-9)


@pytest.mark.parametrize("shape", SHAPES)
def test_singular_value_exactly_at_the_cutoff_is_dropped(shape):
    """σ_2 = 1e-6·σ_max exactly (a diagonal J, whose SVD is exact): dropped, as numpy.linalg.pinv documents
    ("less than or equal to rcond·σ_max are set to zero"), which pinv is specified to match.

    Kills: `sigma > cut` turned into `sigma >= cut`."""
    J = np.zeros(shape)
    J[0, 0], J[1, 1] = 2.0, 2e-6
    expected = np.zeros(shape[::-1])
    expected[0, 0] = 0.5
    np.testing.assert_array_equal(pinv(J), expected)


def test_zero_matrix():
    """J = 0 has J⁺ = 0: nothing is kept."""
    np.testing.assert_array_equal(pinv(np.zeros((8, 6))), np.zeros((6, 8)))


@settings(max_examples=150, deadline=None)
@given(jacobians())
def test_pinv_matches_the_constructed_pseudo_inverse(kj):
    """Well-conditioned and deliberately rank-deficient 8×6 / 8×7 J, singular values a decade above the
    cut-off (kept) and exactly 0 or ≥ two decades below it (dropped).

    Kills: cut-off 1e-9 or below (keeps a 1e-8·σ_max value), 1e-4 (drops 1e-5·σ_max),
    a cut relative to the last instead of the first singular value."""
    expected = kj.pinv()
    scale = float(np.max(np.abs(expected)))
    np.testing.assert_allclose(pinv(kj.J), expected, atol=1e-8 * scale)
    V_kept = kj.V[:, : kj.sigma.size][:, kj.kept]
    np.testing.assert_allclose(classic_projector(kj.J), np.eye(kj.J.shape[1]) - V_kept @ V_kept.T, atol=1e-8)


def test_the_given_rcond_is_the_one_used():
    """σ = (1, 1e-3): with rcond = 1e-2 the second value is below 1e-2·σ_max and cut (J⁺ = diag(1, 0)); the
    default 1e-6 would keep it (J⁺ = diag(1, 1000)). Kills: `pinv` not passing rcond on to `pinv_factors`."""
    J = np.diag([1.0, 1e-3])
    np.testing.assert_array_equal(pinv(J, rcond=1e-2), np.diag([1.0, 0.0]))
    np.testing.assert_allclose(pinv(J), np.diag([1.0, 1e3]), rtol=1e-12)
