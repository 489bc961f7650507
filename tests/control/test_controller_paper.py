"""RedundancyController.compute against the paper's formulas assembled here in plain numpy.

q̇ = q̇_main + P g with q̇_main ∈ {q̇_e (eq 2), q̇_‖e‖ (eq 10), q̇_λ (eq 27)}, P ∈ {P_e (eq 2), P_‖e‖ (eq 9),
P_λ (eq 24)}, λ ∈ {λ0, λ0‖e‖ (Fig. 2d), λ0β (eq 30, 31)}; (classic, switched, constant) is eq 29 and
(classic, switched, beta) is eq 31. The secondary task is the paper's constant camera twist, g = J_cam⁺ v.
J⁺ is the one of J's construction (control_strategies), not the library's pinv.

Kills (each checked by applying it to src/ and running this file): P_‖e‖ wired from J instead of J_‖e‖
(P_norm = P_e); q̇_‖e‖ with ‖e‖ instead of ‖e‖²; λ̄ of the projector used for the law or the reverse;
the gain schedule's λ not applied to one of the laws; the β schedule with λ̄²; P applied to q̇_main or not
to g; a secondary task summed after projection with the wrong sign.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from control_strategies import jacobians
from hypothesis import given, settings
from hypothesis import strategies as st

from vsredund.control import (
    ConstantTwist,
    Context,
    ControllerConfig,
    GainSchedule,
    Law,
    Projector,
    RedundancyController,
)

E0, E1 = 0.1, 0.3
GAIN0 = 0.7


def paper_weight(error_norm: float) -> float:
    """λ̄ of eq 25 with λ of eq 26."""
    if error_norm > E1:
        return 1.0
    if error_norm < E0:
        return 0.0

    def lam(x: float) -> float:
        return 1.0 / (1.0 + math.exp(-12.0 * (x - E0) / (E1 - E0) + 6.0))

    return (lam(error_norm) - lam(E0)) / (lam(E1) - lam(E0))


def paper_command(law, projector, schedule, e, J, J_pinv, g):
    """(q̇, q̇_main, P, λ) from eq 2, 9, 10, 24, 25–27, 30 written out."""
    n = J.shape[1]
    norm = float(np.linalg.norm(e))
    w = paper_weight(norm)
    beta = 1.0 - w + norm * w  # eq 30
    gain = {"constant": GAIN0, "error-norm": GAIN0 * norm, "beta": GAIN0 * beta}[schedule]
    Jt_e = J.T @ e
    q_e = -gain * J_pinv @ e  # eq 2
    q_n = -gain * (e @ e) / (Jt_e @ Jt_e) * Jt_e  # eq 10
    P_e = np.eye(n) - J_pinv @ J  # eq 2
    P_n = np.eye(n) - np.outer(Jt_e, Jt_e) / (Jt_e @ Jt_e)  # eq 9
    q_main = {"classic": q_e, "norm": q_n, "blend": w * q_n + (1.0 - w) * q_e}[law]  # eq 27
    P = {"classic": P_e, "norm": P_n, "switched": w * P_n + (1.0 - w) * P_e}[projector]  # eq 24
    return q_main + P @ g, q_main, P, gain


COMBINATIONS = list(itertools.product(Law, Projector, GainSchedule))


@pytest.mark.parametrize(("law", "projector", "schedule"), COMBINATIONS, ids=lambda c: str(c))
@settings(max_examples=25, deadline=None)
@given(
    kj=jacobians(small_kept=False),
    error_norm=st.floats(0.02, 0.6),  # below e0, inside [e0, e1] and above e1
    seed=st.integers(0, 2**32 - 1),
)
def test_compute_matches_the_paper(law, projector, schedule, kj, error_norm, seed):
    rng = np.random.default_rng(seed)
    k, n = kj.J.shape
    e = rng.normal(size=k)
    e *= error_norm / np.linalg.norm(e)
    twist = rng.uniform(-0.1, 0.1, 6)
    if n == 6:  # free camera: the joints are the twist components, g = v
        J_cam, g = None, twist
    else:  # 7-joint arm: g = J_cam⁺ v with J_cam⁺ = J_camᵀ(J_cam J_camᵀ)⁻¹ (full row rank)
        J_cam = rng.normal(size=(6, n))
        g = J_cam.T @ np.linalg.solve(J_cam @ J_cam.T, twist)

    # strings, as a scenario file gives them: the config must turn them into the enums the code compares
    cfg = ControllerConfig(
        law=str(law), projector=str(projector), gain=GAIN0, gain_schedule=str(schedule), e0=E0, e1=E1
    )
    step = RedundancyController(cfg, [ConstantTwist(twist)]).compute(e, kj.J, Context.of(q=np.zeros(n), J_cam=J_cam))
    qdot, q_main, P, gain = paper_command(law, projector, schedule, e, kj.J, kj.pinv(), g)

    assert not step.degenerate  # a random e has a cosine ≈ 1/√8 with range(J), far from the 1e-8 kernel test
    assert step.error_norm == pytest.approx(error_norm, rel=1e-12)
    assert step.switch_weight == pytest.approx(paper_weight(error_norm), abs=1e-12)
    assert step.gain == pytest.approx(gain, rel=1e-12)
    scale = float(np.linalg.norm(q_main)) + float(np.linalg.norm(g))
    np.testing.assert_allclose(step.projector, P, atol=1e-9)
    np.testing.assert_allclose(step.g, g, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(step.qdot_main, q_main, rtol=1e-8, atol=1e-10 * scale)
    np.testing.assert_allclose(step.qdot_secondary, P @ g, rtol=1e-8, atol=1e-10 * scale)
    np.testing.assert_allclose(step.qdot, qdot, rtol=1e-8, atol=1e-10 * scale)
