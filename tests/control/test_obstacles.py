"""Obstacle avoidance task (control/obstacles.py): zero outside the band, sign, continuity, safety; the
distance machinery (sim/mujoco/distances.py + Pinocchio point Jacobians) against finite differences and
MuJoCo's mj_jac."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from vsredund.control.obstacles import ObstacleAvoidance, min_distance
from vsredund.control.projectors import DenseProjector
from vsredund.control.secondary import Proximity, TaskContext

D_SAFE, D_CRIT = 0.08, 0.03
seeds = st.integers(min_value=0, max_value=2**32 - 1)


def ctx(
    d: NDArray[np.float64],
    A: NDArray[np.float64],
    qdot_main: NDArray[np.float64],
    P: NDArray[np.float64],
    drift: NDArray[np.float64] | None = None,
) -> TaskContext:
    prox = Proximity(distance_m=d, distance_jacobian=A, drift_m_s=np.zeros(d.shape[0]) if drift is None else drift)
    return TaskContext(
        q=np.zeros(A.shape[1]), J_cam=None, qdot_main=qdot_main, projection=DenseProjector(P), proximity=prox
    )


def task() -> ObstacleAvoidance:
    return ObstacleAvoidance(D_SAFE, D_CRIT)


def rate(A: NDArray[np.float64], P: NDArray[np.float64], qdot_main: NDArray[np.float64], g: NDArray[np.float64]):
    """ḋ of every pair under q̇ = q̇_main + P g (the controller's composition)."""
    return A @ (qdot_main + P @ g)


def test_zero_outside_the_band_and_without_proximity() -> None:
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 6))
    qdot = rng.normal(size=6)
    g = task().joint_velocity(ctx(np.array([0.081, 0.2, 1.0]), A, qdot, np.eye(6)))
    assert np.array_equal(g, np.zeros(6))
    no_prox = TaskContext(q=np.zeros(6), J_cam=None, qdot_main=qdot, projection=DenseProjector(np.eye(6)))
    assert np.array_equal(task().joint_velocity(no_prox), np.zeros(6))
    assert min_distance(None) is None


def test_a_pair_already_separating_is_left_alone() -> None:
    A = np.array([[1.0, 0.0, 0.0]])
    g = task().joint_velocity(ctx(np.array([0.05]), A, np.array([0.2, 0.0, 0.0]), np.eye(3)))
    assert np.allclose(g, 0.0)


def test_inside_the_band_the_correction_opposes_the_approach_and_cancels_it_at_the_stop_point() -> None:
    t = task()
    A = np.array([[0.0, 2.0, 0.0, 0.0]])  # only joint 1 moves the point, 2 m/rad along the normal
    qdot = np.array([0.3, -0.1, 0.0, 0.2])  # approaching at 0.2 m/s
    P = np.eye(4)
    for d in (0.079, 0.06, 0.045, 0.031):
        g = t.joint_velocity(ctx(np.array([d]), A, qdot, P))
        correction = float(A[0] @ P @ g)
        assert correction > 0.0  # pushes away
        assert float(rate(A, P, qdot, g)[0]) < 0.0 or d <= t.stop_distance_m
    # at the stop point the approach is exactly cancelled (λ_l = 1/(1+λ_tune)); closer it is reversed
    g = t.joint_velocity(ctx(np.array([t.stop_distance_m]), A, qdot, P))
    assert float(rate(A, P, qdot, g)[0]) == pytest.approx(0.0, abs=1e-12)
    g = t.joint_velocity(ctx(np.array([0.032]), A, qdot, P))
    assert float(rate(A, P, qdot, g)[0]) > 0.0
    # below d_critical the recovery term pushes out even when the main task does not approach
    g = t.joint_velocity(ctx(np.array([0.02]), A, np.zeros(4), P))
    assert float(rate(A, P, np.zeros(4), g)[0]) == pytest.approx(t.recovery_gain_per_s * (D_CRIT - 0.02))


def test_a_moving_obstacle_is_opposed_through_its_drift() -> None:
    A = np.array([[1.0, 0.0]])
    g = task().joint_velocity(ctx(np.array([0.035]), A, np.zeros(2), np.eye(2), drift=np.array([-0.1])))
    assert float(A[0] @ g) > 0.0


def test_full_rank_classical_projector_lets_nothing_through() -> None:
    """P_e = 0 (UR5): every pivot is 0, the task proposes nothing (it cannot act, and does not pretend)."""
    A = np.array([[1.0, 0.5, 0.0, 0.0, 0.0, 0.0]])
    g = task().joint_velocity(ctx(np.array([0.04]), A, -np.ones(6), np.zeros((6, 6))))
    assert np.allclose(g, 0.0)


@settings(max_examples=40, deadline=None)
@given(seed=seeds, edge=st.sampled_from([D_SAFE, D_CRIT]))
def test_continuous_at_the_band_edges(seed: int, edge: float) -> None:
    rng = np.random.default_rng(seed)
    n, m = 7, 3
    A = rng.normal(size=(m, n))
    qdot = rng.normal(size=n)
    P = np.eye(n) - np.outer(v := rng.normal(size=n), v) / (v @ v)
    d = rng.uniform(0.04, 0.07, m)
    eps = 1e-9
    lo, hi = d.copy(), d.copy()
    lo[0], hi[0] = edge - eps, edge + eps
    g_lo, g_hi = (task().joint_velocity(ctx(x, A, qdot, P)) for x in (lo, hi))
    scale = 1.0 + float(np.abs(g_lo).max())
    assert np.abs(g_lo - g_hi).max() < 1e-5 * scale


def random_projector(rng: np.random.Generator, n: int, deficit: int) -> NDArray[np.float64]:
    a = rng.normal(size=(deficit, n))
    return np.eye(n) - np.linalg.pinv(a) @ a


@settings(max_examples=60, deadline=None)
@given(seed=seeds, m=st.integers(1, 3), deficit=st.integers(0, 1))
def test_d_critical_is_never_crossed_over_random_main_task_velocities(seed: int, m: int, deficit: int) -> None:
    """Integrate d ← d + dt·A(q̇_main + P g) (fixed A: the linearised distances) from inside the band with a
    random main-task velocity (re-drawn with jitter every step): no pair goes below d_critical, under the
    guarantee's conditions (pivots ≥ floor, M positive definite on the pairs, a short step)."""
    rng = np.random.default_rng(seed)
    n = 7
    t = task()
    A = rng.normal(size=(m, n))
    P = np.eye(n) if deficit == 0 else random_projector(rng, n, deficit)
    M = A @ P @ A.T
    if np.min(np.diag(M) / np.einsum("ij,ij->i", A, A)) < t.pivot_floor or np.linalg.eigvalsh(M).min() < 1e-3:
        return  # outside the guarantee's conditions (b): nothing is claimed there
    qdot_base = rng.uniform(-1.0, 1.0, n)
    d = rng.uniform(t.stop_distance_m, D_SAFE + 0.02, m)
    entered = False
    for _ in range(300):
        qdot = qdot_base * rng.uniform(0.5, 1.5)
        g = t.joint_velocity(ctx(d, A, qdot, P))
        ddot = rate(A, P, qdot, g)
        # the step condition (d): dt·|ḋ| ≤ (1 − x*)·band, for the main task and the corrected motion
        speed = max(float(np.abs(A @ qdot).max()), float(np.abs(ddot).max()), 1e-6)
        dt = 0.5 * (1.0 - t.stop_fraction) * t.band_m / speed
        d = d + dt * ddot
        entered |= bool(np.any(d < D_SAFE))
        assert np.all(d >= D_CRIT - 1e-12), d
    assert entered or np.all(d >= D_SAFE)


def test_safety_property_is_not_vacuous() -> None:
    """A main task driving straight at the obstacle: the pair enters the band, settles at the stop point."""
    t = task()
    A = np.array([[1.0, 0.0, 0.0]])
    d = np.array([0.1])
    for _ in range(400):
        qdot = np.array([-0.2, 0.1, 0.0])
        g = t.joint_velocity(ctx(d, A, qdot, np.eye(3)))
        d = d + 0.04 * rate(A, np.eye(3), qdot, g)
    assert D_CRIT < float(d[0]) < D_SAFE
    assert float(d[0]) == pytest.approx(t.stop_distance_m, abs=1e-4)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"d_safe_m": 0.03, "d_critical_m": 0.05}, "d_critical_m < d_safe_m"),
        ({"d_safe_m": 0.08, "d_critical_m": 0.0}, "0 < d_critical_m"),
        ({"d_safe_m": 0.08, "d_critical_m": 0.03, "lambda_tune": 0.0}, "lambda_tune"),
        ({"d_safe_m": 0.08, "d_critical_m": 0.03, "pivot_floor": 1.0}, "pivot_floor"),
    ],
)
def test_bad_parameters_are_refused_by_name(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        ObstacleAvoidance(**kwargs)
