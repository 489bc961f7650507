"""Property tests of the paper's operators (eq 2, 5, 6, 9, 10, 24, 27) on random J of every shape."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from vsredund.control import (
    ControllerConfig,
    RedundancyController,
    blend_law,
    classic_law,
    classic_projector,
    norm_jacobian,
    norm_jacobian_pinv,
    norm_law,
    norm_projector,
    switch_weight,
    switched_projector,
)
from vsredund.control.secondary import ConstantJointVelocity

finite = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
# The documented pseudo-inverse cut-off (ViSP's vpServo default), written out rather than imported so that a
# changed PINV_RCOND fails here instead of moving the expectation with it.
CUTOFF = 1e-6


@st.composite
def task(draw):
    """A random task (J: k×n, e: k, g: n) with e not (numerically) in Ker(Jᵀ)."""
    k = draw(st.integers(1, 8))
    n = draw(st.integers(1, 8))
    J = draw(arrays(np.float64, (k, n), elements=finite))
    e = draw(arrays(np.float64, (k,), elements=finite))
    g = draw(arrays(np.float64, (n,), elements=finite))
    # an absolute floor: tiny e and e near Ker(Jᵀ) are sampled by tests/control/ with a known SVD instead
    scale = max(1.0, float(np.linalg.norm(J)) * float(np.linalg.norm(e)))
    assume(np.linalg.norm(J.T @ e) > 1e-3 * scale)
    return J, e, g


def _rank(M: np.ndarray) -> int:
    return int(np.linalg.matrix_rank(M, tol=1e-8))


@settings(max_examples=200, deadline=None)
@given(task())
def test_classic_projector_is_an_orthogonal_projector_onto_ker_J(t):
    J, _, _ = t
    P = classic_projector(J)
    np.testing.assert_allclose(P, P.T, atol=1e-9)
    np.testing.assert_allclose(P @ P, P, atol=1e-8)
    # J⁺ drops singular values below CUTOFF·σ_max, so J P = 0 up to those dropped values
    sigma = np.linalg.svd(J, compute_uv=False)
    cut = CUTOFF * sigma[0]
    np.testing.assert_allclose(J @ P, 0.0, atol=1.01 * cut + 1e-9 * max(1.0, sigma[0]))
    assert _rank(P) == J.shape[1] - int(np.count_nonzero(sigma > cut))


@settings(max_examples=200, deadline=None)
@given(task())
def test_norm_projector_is_large_and_leaves_the_norm_unchanged(t):
    J, e, g = t
    n = J.shape[1]
    P = norm_projector(e, J)
    np.testing.assert_allclose(P, P.T, atol=1e-9)
    np.testing.assert_allclose(P @ P, P, atol=1e-8)
    assert _rank(P) >= n - 1  # section II: at least rank n − 1 whatever rank(J)
    scale = np.linalg.norm(J) * np.linalg.norm(e) * max(1.0, np.linalg.norm(g))
    np.testing.assert_allclose(norm_jacobian(e, J) @ P, 0.0, atol=1e-9 * max(1.0, np.linalg.norm(J)))
    # eᵀ J P_‖e‖ g = 0: the secondary motion does not change ‖e‖ to first order (eq 4, 8).
    assert abs(e @ J @ P @ g) <= 1e-9 * scale


@settings(max_examples=200, deadline=None)
@given(task())
def test_norm_jacobian_pinv_is_the_pseudo_inverse(t):
    J, e, _ = t
    Jn = norm_jacobian(e, J)
    np.testing.assert_allclose(norm_jacobian_pinv(e, J), np.linalg.pinv(Jn), rtol=1e-7, atol=1e-10)


@settings(max_examples=200, deadline=None)
@given(task(), st.floats(0.1, 2.0))
def test_norm_law_decreases_the_norm_exponentially(t, gain):
    J, e, _ = t
    qdot = norm_law(gain, e, J)
    # η̇ = J_‖e‖ q̇ = −λ‖e‖  (eq 7)
    np.testing.assert_allclose(norm_jacobian(e, J) @ qdot, [-gain * np.linalg.norm(e)], rtol=1e-7)


@settings(max_examples=100, deadline=None)
@given(task(), st.floats(0.0, 0.05), st.floats(0.1, 1.0))
def test_switched_operator_and_law_tend_to_classic_at_e0(t, e0, width):
    J, e, _ = t
    e1 = e0 + width
    P_e = classic_projector(J)
    P_n = norm_projector(e, J)
    q_e = classic_law(0.5, e, J)
    q_n = norm_law(0.5, e, J)
    # w·a + (1 − w)·b − b is exact up to a few ulps of the operands: a J with tiny entries has a J⁺ (and q̇)
    # of 1e5, whose round-off alone is 1e-11 (hypothesis found J = 3.4e-5 · 11ᵀ, e = (9, 9))
    round_off = 1e-12 + 8 * np.finfo(float).eps * sum(map(np.linalg.norm, (P_n, P_e, q_n, q_e)))
    previous = np.inf
    for delta in (1e-1, 1e-2, 1e-3, 1e-4):
        w = switch_weight(e0 + delta * width, e0, e1)
        gap = np.linalg.norm(switched_projector(w, P_n, P_e) - P_e) + np.linalg.norm(blend_law(w, q_n, q_e) - q_e)
        assert gap <= previous + round_off
        previous = gap
    # (absolute slack: where both operators coincide, e.g. k = n = 1, the gap is pure round-off)
    assert previous <= 1e-3 * (np.linalg.norm(P_n - P_e) + np.linalg.norm(q_n - q_e)) + round_off
    assert switch_weight(e0, e0, e1) == 0.0


def test_full_rank_classic_projector_is_zero():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(8, 6))
    np.testing.assert_allclose(classic_projector(J), 0.0, atol=1e-12)


def test_zero_error_falls_back_without_nan():
    J = np.random.default_rng(1).normal(size=(8, 6))
    e = np.zeros(8)
    step = RedundancyController(
        ControllerConfig(law="norm", projector="norm"), [ConstantJointVelocity(np.ones(6))]
    ).compute(e, J)
    assert step.degenerate
    assert np.all(np.isfinite(step.qdot))
    np.testing.assert_allclose(step.qdot_main, 0.0)
    np.testing.assert_allclose(step.projector, classic_projector(J), atol=1e-12)
    assert np.all(np.isfinite(norm_law(0.5, e, J))) and np.all(np.isfinite(norm_projector(e, J)))


def test_error_in_kernel_of_Jt_falls_back_to_classic():
    rng = np.random.default_rng(2)
    J = rng.normal(size=(8, 6))
    U, _, _ = np.linalg.svd(J)
    e = U[:, 7] * 0.3  # orthogonal to range(J): Jᵀe = 0, the singularity of eq 10
    step = RedundancyController(ControllerConfig(law="blend", projector="switched", e0=0.1, e1=0.2)).compute(e, J)
    assert step.degenerate and step.law_weight == 0.0 and step.projector_weight == 0.0
    assert np.all(np.isfinite(step.qdot))
    np.testing.assert_allclose(step.qdot, classic_law(0.5, e, J), atol=1e-12)


def test_rank_deficient_jacobian_is_inverted_with_the_cutoff():
    rng = np.random.default_rng(3)
    J = rng.normal(size=(8, 3)) @ rng.normal(size=(3, 6))  # rank 3
    J_noisy = J + 1e-9 * rng.normal(size=J.shape)  # below the 1e-6 relative cut-off
    P = classic_projector(J_noisy)
    assert _rank(P) == 3
    e = rng.normal(size=8)
    q = classic_law(0.5, e, J_noisy)
    assert np.all(np.isfinite(q)) and np.linalg.norm(q) < 1e3


@pytest.mark.parametrize(
    ("e", "J", "word"),
    [
        (np.array([np.nan, 0.0]), np.eye(2), "e must be finite"),
        (np.zeros(3), np.eye(2), "J must have 3 rows"),
        (np.zeros((2, 1)), np.eye(2), "e must be a 1-D vector"),
        (np.zeros(2), np.array([[np.inf, 0.0], [0.0, 1.0]]), "J must be finite"),
    ],
)
def test_bad_input_names_the_argument(e, J, word):
    with pytest.raises(ValueError, match=word):
        RedundancyController(ControllerConfig()).compute(e, J)


@pytest.mark.parametrize(
    ("kwargs", "word"),
    [({"e0": 0.5, "e1": 0.3}, "e0 must be < e1"), ({"gain": -1.0}, "gain"), ({"law": "fast"}, "fast")],
)
def test_bad_controller_configuration(kwargs, word):
    with pytest.raises(ValueError, match=word):
        ControllerConfig(**kwargs)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 8), st.integers(1, 8), st.integers(0, 8), st.integers(0, 2**32 - 1))
def test_pinv_matches_numpy_with_the_same_cutoff(k, n, rank, seed):
    from vsredund.control import pinv

    rng = np.random.default_rng(seed)
    r = min(rank, k, n)
    J = rng.normal(size=(k, r)) @ rng.normal(size=(r, n)) if r else np.zeros((k, n))
    np.testing.assert_allclose(pinv(J), np.linalg.pinv(J, rcond=CUTOFF), atol=1e-9)
