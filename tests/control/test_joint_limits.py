"""Joint-limit avoidance tasks (control/joint_limits.py): invariants, continuity, gradient, safety."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from numpy.typing import NDArray

from vsredund.control.joint_limits import (
    GradientJointLimitAvoidance,
    IterativeJointLimitAvoidance,
    band_occupancy,
    joint_margin,
)
from vsredund.control.projectors import DenseProjector
from vsredund.control.secondary import TaskContext, combined_velocity

FAST = settings(max_examples=60, deadline=None)
seeds = st.integers(min_value=0, max_value=2**32 - 1)


def ctx(q: NDArray[np.float64], qdot_main: NDArray[np.float64], projector: NDArray[np.float64]) -> TaskContext:
    return TaskContext(q=q, J_cam=None, qdot_main=qdot_main, projection=DenseProjector(projector))


def random_limits(rng: np.random.Generator, n: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    q_min = rng.uniform(-3.0, 0.0, n)
    return q_min, q_min + rng.uniform(0.5, 6.0, n)


def random_projector(rng: np.random.Generator, n: int, rank_deficit: int) -> NDArray[np.float64]:
    """Orthogonal projector onto the null space of a random rank_deficit×n matrix (P_e's shape)."""
    a = rng.normal(size=(rank_deficit, n))
    return np.eye(n) - np.linalg.pinv(a) @ a


def line_projector(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """I − aaᵀ/‖a‖²: the shape of the large projection operator P_‖e‖ (rank n − 1)."""
    return np.eye(a.shape[0]) - np.outer(a, a) / float(a @ a)


def make_iterative(rng: np.random.Generator, n: int, **kw: float) -> IterativeJointLimitAvoidance:
    q_min, q_max = random_limits(rng, n)
    params = {
        "rho": rng.uniform(0.05, 0.45),
        "rho1": rng.uniform(0.1, 0.9),
        "lambda_tune": rng.uniform(0.1, 1.0),
    }
    params.update(kw)
    return IterativeJointLimitAvoidance(q_min, q_max, **params)


def make_gradient(rng: np.random.Generator, n: int) -> GradientJointLimitAvoidance:
    q_min, q_max = random_limits(rng, n)
    return GradientJointLimitAvoidance(q_min, q_max, rho=rng.uniform(0.05, 0.45), gain_rad_s=rng.uniform(0.1, 5))


# ------------------------------------------------------------------------------------------------------
# parameter validation
# ------------------------------------------------------------------------------------------------------

LIM = (np.array([-1.0, -2.0]), np.array([1.0, 2.0]))


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rho": 0.0}, r"0 < rho < 0.5"),
        ({"rho": 0.5}, r"0 < rho < 0.5"),
        ({"rho": math.nan}, r"\[joint_limits\] rho must be a finite number"),
        ({"rho1": 0.0}, r"0 < rho1 < 1"),
        ({"rho1": 1.0}, r"0 < rho1 < 1"),
        ({"lambda_tune": 0.0}, r"0 < lambda_tune <= 1"),
        ({"lambda_tune": 1.5}, r"0 < lambda_tune <= 1"),
        ({"recovery_gain_per_s": 0.0}, r"\[joint_limits\] recovery_gain must be > 0"),
        ({"recovery_gain_per_s": math.inf}, r"\[joint_limits\] recovery_gain must be a finite number"),
        ({"pivot_floor": 0.0}, r"0 < pivot_floor < 1"),
        ({"max_correction_rad_s": -1.0}, r"\[joint_limits\] max_correction must be > 0"),
    ],
)
def test_iterative_rejects_bad_parameters(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        IterativeJointLimitAvoidance(*LIM, **kwargs)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"rho": -0.1}, r"0 < rho < 0.5"),
        ({"rho": 0.7}, r"0 < rho < 0.5"),
        ({"gain_rad_s": 0.0}, r"\[joint_limits\] gain must be > 0"),
        ({"gain_rad_s": -2.0}, r"\[joint_limits\] gain must be > 0"),
    ],
)
def test_gradient_rejects_bad_parameters(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        GradientJointLimitAvoidance(*LIM, **kwargs)


@pytest.mark.parametrize("cls", [GradientJointLimitAvoidance, IterativeJointLimitAvoidance])
def test_limits_are_validated(cls: type) -> None:
    with pytest.raises(ValueError, match=r"q_min_rad < q_max_rad.*joints \[1\]"):
        cls(np.array([0.0, 1.0]), np.array([1.0, 1.0]))
    with pytest.raises(ValueError, match=r"q_max_rad must have 2 components"):
        cls(np.zeros(2), np.ones(3))
    with pytest.raises(ValueError, match=r"q_min_rad must be finite"):
        cls(np.array([0.0, math.nan]), np.ones(2))
    task = cls(*LIM)
    with pytest.raises(ValueError, match=r"^(ctx\.q|q_rad) must have 2 components"):
        task.joint_velocity(ctx(np.zeros(3), np.zeros(3), np.eye(3)))


@pytest.mark.parametrize("cls", [GradientJointLimitAvoidance, IterativeJointLimitAvoidance])
def test_limits_are_copied_and_read_only(cls: type) -> None:
    q_min, q_max = np.array([-1.0]), np.array([1.0])
    task = cls(q_min, q_max)
    q_min[0], q_max[0] = 0.9, 0.95  # the task keeps its own copies
    assert (task.q_min_rad[0], task.q_max_rad[0]) == (-1.0, 1.0)
    with pytest.raises(ValueError):
        task.q_min_rad[0] = 0.0
    with pytest.raises(ValueError):
        task.q_max_rad[0] = 0.0


# ------------------------------------------------------------------------------------------------------
# thresholds and helpers
# ------------------------------------------------------------------------------------------------------


def test_thresholds_match_visp_definitions() -> None:
    task = IterativeJointLimitAvoidance(np.array([-1.0]), np.array([3.0]), rho=0.1, rho1=0.3)
    assert task.activation_min_rad[0] == pytest.approx(-0.6)  # q_min + ρΔq
    assert task.activation_max_rad[0] == pytest.approx(2.6)
    assert task.critical_min_rad[0] == pytest.approx(-0.72)  # q_l0 − ρρ1Δq
    assert task.critical_max_rad[0] == pytest.approx(2.72)
    # the stop point lies strictly inside the critical band
    assert task.critical_min_rad[0] < task.stop_min_rad[0] < task.activation_min_rad[0]
    assert 0.5 < task.stop_fraction < 1.0


def test_band_occupancy_and_margin() -> None:
    q_min, q_max = np.array([-1.0, 0.0, 0.0]), np.array([1.0, 10.0, 1.0])
    q = np.array([-0.85, 5.0, 0.97])  # joint 0 in its lower band, 1 safe, 2 in its upper band
    assert band_occupancy(q, q_min, q_max, 0.1).tolist() == [True, False, True]
    assert band_occupancy(q, q_min, q_max, 0.04).tolist() == [False, False, True]
    assert joint_margin(q, q_min, q_max) == pytest.approx(0.03)
    assert joint_margin(np.array([-1.2, 5.0, 0.5]), q_min, q_max) == pytest.approx(-0.2)
    with pytest.raises(ValueError, match=r"0 < rho < 0.5"):
        band_occupancy(q, q_min, q_max, 0.6)


# ------------------------------------------------------------------------------------------------------
# zero outside the activation band, sign inside
# ------------------------------------------------------------------------------------------------------


@FAST
@given(seed=seeds, n=st.integers(1, 7), which=st.sampled_from(["gradient", "iterative"]))
def test_zero_outside_activation_band(seed: int, n: int, which: str) -> None:
    rng = np.random.default_rng(seed)
    task = make_gradient(rng, n) if which == "gradient" else make_iterative(rng, n)
    low = task.q_min_rad + task.rho * (task.q_max_rad - task.q_min_rad)
    high = task.q_max_rad - task.rho * (task.q_max_rad - task.q_min_rad)
    q = rng.uniform(low, high)  # inside the safe interval (thresholds included)
    on_edge = rng.random(n) < 0.3  # some joints exactly at a threshold
    q[on_edge] = np.where(rng.random(n) < 0.5, low, high)[on_edge]
    g = task.joint_velocity(ctx(q, rng.normal(size=n) * 3, random_projector(rng, n, rng.integers(0, n))))
    assert np.array_equal(g, np.zeros(n))
    assert not band_occupancy(q, task.q_min_rad, task.q_max_rad, task.rho).any()


@FAST
@given(seed=seeds, n=st.integers(1, 7), rank_deficient=st.booleans(), upper=st.booleans())
def test_iterative_opposes_motion_towards_the_limit(seed: int, n: int, rank_deficient: bool, upper: bool) -> None:
    """One joint in its band, moving towards the limit: its projected correction opposes that motion and
    is exactly the target t_i (P = I or random rank-deficient P, P_ii above the pivot floor)."""
    rng = np.random.default_rng(seed)
    task = make_iterative(rng, n)
    projector = random_projector(rng, n, int(rng.integers(1, n))) if rank_deficient and n > 1 else np.eye(n)
    i = int(rng.integers(n))
    assume(projector[i, i] >= task.pivot_floor)
    q = (task.activation_min_rad + task.activation_max_rad) / 2
    depth = rng.uniform(0.01, 1.5)  # into the critical band, even a little beyond q_l1
    sign = 1.0 if upper else -1.0
    threshold = task.activation_max_rad[i] if upper else task.activation_min_rad[i]
    q[i] = threshold + sign * depth * task.critical_band_rad[i]
    qdot = rng.normal(size=n)
    qdot[i] = sign * rng.uniform(0.05, 3.0)  # towards the limit
    g = task.joint_velocity(ctx(q, qdot, projector))
    effect = (projector @ g)[i]
    assert np.sign(effect) == -np.sign(qdot[i])
    t, _, _ = task.targets(q, qdot)
    assert effect == pytest.approx(t[i], rel=1e-9, abs=1e-12)
    # moving away from the limit instead: nothing to do inside the critical band
    if depth <= 1.0:
        qdot[i] = -qdot[i]
        assert np.allclose(task.joint_velocity(ctx(q, qdot, projector)), 0.0)


@FAST
@given(seed=seeds, n=st.integers(1, 7), rank_deficient=st.booleans(), upper=st.booleans())
def test_gradient_pushes_inwards(seed: int, n: int, rank_deficient: bool, upper: bool) -> None:
    rng = np.random.default_rng(seed)
    task = make_gradient(rng, n)
    projector = random_projector(rng, n, int(rng.integers(1, n))) if rank_deficient and n > 1 else np.eye(n)
    i = int(rng.integers(n))
    assume(projector[i, i] > 1e-6)
    span = task.q_max_rad - task.q_min_rad
    q = (task.q_min_rad + task.q_max_rad) / 2
    inside = rng.uniform(0.01, 1.0) * task.rho * span[i]
    q[i] = task.q_max_rad[i] - task.rho * span[i] + inside if upper else task.q_min_rad[i] + task.rho * span[i] - inside
    effect = (projector @ task.joint_velocity(ctx(q, rng.normal(size=n), projector)))[i]
    # the main task moving towards the limit has the sign of `upper`: the task's effect is opposite
    assert np.sign(effect) == (-1.0 if upper else 1.0)


# ------------------------------------------------------------------------------------------------------
# continuity and gradient
# ------------------------------------------------------------------------------------------------------


def _edge_jumps(task: object, q: NDArray[np.float64], i: int, edge: float, qdot, projector) -> list[float]:
    jumps = []
    for eps in (1e-3, 1e-5, 1e-7, 1e-9):
        qa, qb = q.copy(), q.copy()
        qa[i], qb[i] = edge - eps, edge + eps
        ga = task.joint_velocity(ctx(qa, qdot, projector))  # type: ignore[attr-defined]
        gb = task.joint_velocity(ctx(qb, qdot, projector))  # type: ignore[attr-defined]
        jumps.append(float(np.max(np.abs(ga - gb))))
    return jumps


@FAST
@given(seed=seeds, n=st.integers(2, 7), edge=st.sampled_from(["l0_min", "l0_max", "l1_min", "l1_max"]))
def test_iterative_continuous_across_band_edges(seed: int, n: int, edge: str) -> None:
    """Joint 0 crosses a threshold while other joints sit in their bands and P couples them."""
    rng = np.random.default_rng(seed)
    task = make_iterative(rng, n)
    projector = line_projector(rng.normal(size=n))
    q = rng.uniform(task.critical_min_rad, task.critical_max_rad)
    edges = {
        "l0_min": task.activation_min_rad,
        "l0_max": task.activation_max_rad,
        "l1_min": task.critical_min_rad,
        "l1_max": task.critical_max_rad,
    }
    occupied = band_occupancy(q, task.q_min_rad, task.q_max_rad, task.rho) | (np.arange(n) == 0)
    idx = np.flatnonzero(occupied)
    assume(np.min(np.diag(projector)[idx]) >= task.pivot_floor)
    assume(np.linalg.eigvalsh(projector[np.ix_(idx, idx)])[0] > 1e-2)  # well-conditioned coupled rows
    jumps = _edge_jumps(task, q, 0, float(edges[edge][0]), rng.normal(size=n) * 2, projector)
    assert jumps[-1] < 1e-5
    assert jumps[-1] <= jumps[0] + 1e-12


@FAST
@given(seed=seeds, n=st.integers(1, 7), upper=st.booleans())
def test_gradient_continuous_across_band_edges(seed: int, n: int, upper: bool) -> None:
    rng = np.random.default_rng(seed)
    task = make_gradient(rng, n)
    span = task.q_max_rad - task.q_min_rad
    edge = task.q_max_rad[0] - task.rho * span[0] if upper else task.q_min_rad[0] + task.rho * span[0]
    q = rng.uniform(task.q_min_rad, task.q_max_rad)
    jumps = _edge_jumps(task, q, 0, float(edge), np.zeros(n), np.eye(n))
    assert jumps[-1] < 1e-8


def test_iterative_continuous_in_main_velocity() -> None:
    """The sign test keeps only the component towards the limit: the correction fades to 0 with it."""
    task = IterativeJointLimitAvoidance(np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    q = np.array([-0.84, 0.0])
    for eps in (1e-3, 1e-6, 1e-9):
        g = task.joint_velocity(ctx(q, np.array([-eps, 0.0]), np.eye(2)))
        assert np.max(np.abs(g)) <= 2 * eps


@FAST
@given(seed=seeds, n=st.integers(1, 7))
def test_gradient_matches_finite_differences(seed: int, n: int) -> None:
    rng = np.random.default_rng(seed)
    task = make_gradient(rng, n)
    q = rng.uniform(task.q_min_rad - 0.1, task.q_max_rad + 0.1)  # all regions, limits crossed too
    h = 1e-6
    numeric = np.array([(task.cost(q + h * e) - task.cost(q - h * e)) / (2 * h) for e in np.eye(n)])
    np.testing.assert_allclose(task.gradient(q), numeric, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(task.joint_velocity(ctx(q, np.zeros(n), np.eye(n))), -task.gain_rad_s * numeric,
                               rtol=1e-5, atol=1e-6)  # fmt: skip


def test_gradient_cost_values() -> None:
    task = GradientJointLimitAvoidance(np.array([0.0]), np.array([2.0]), rho=0.25)  # thresholds 0.5, 1.5
    assert task.cost(np.array([1.0])) == 0.0
    assert task.cost(np.array([0.1])) == pytest.approx(0.5 * 0.4**2 / 2.0)
    assert task.gradient(np.array([1.9]))[0] == pytest.approx(0.4 / 2.0)


# ------------------------------------------------------------------------------------------------------
# the skipped-correction bug, non-free joints, coupling, caps
# ------------------------------------------------------------------------------------------------------


def test_fast_main_task_is_still_corrected() -> None:
    """ViSP skips joint i when |q̇_i| / P_ii ≥ 1: here with 2 rad/s and P_ii = 0.5 it must not."""
    task = IterativeJointLimitAvoidance(np.array([-1.0, -1.0]), np.array([1.0, 1.0]))
    projector = line_projector(np.array([1.0, 1.0]))  # P_ii = 0.5
    q = np.array([-0.855, 0.0])  # beyond the stop point, inside q_l1 = −0.86
    qdot = np.array([-2.0, 0.0])
    net = qdot + projector @ task.joint_velocity(ctx(q, qdot, projector))
    lam_l = task.targets(q, qdot)[1][0]
    assert net[0] == pytest.approx(-2.0 * (1.0 - (1.0 + task.lambda_tune) * lam_l))
    assert net[0] > 0.0  # reversed: moving away from the lower limit


def test_not_free_joint_gets_a_bounded_correction_filtered_by_p() -> None:
    """P_ii = 0 (joint 0 not free in the null space): the pivot-scaled correction t·P_ii/ε² vanishes."""
    task = IterativeJointLimitAvoidance(np.full(3, -1.0), np.full(3, 1.0), max_correction_rad_s=5.0)
    projector = line_projector(np.array([1.0, 0.0, 0.0]))  # P = diag(0, 1, 1)
    q = np.array([-0.85, -0.85, 0.0])
    qdot = np.array([-1.0, -1.0, 0.0])
    g = task.joint_velocity(ctx(q, qdot, projector))
    t, _, _ = task.targets(q, qdot)
    assert g[0] == pytest.approx(min(t[0] * projector[0, 0] / task.pivot_floor**2, 5.0))  # pivot-scaled, capped
    effect = projector @ g
    assert effect[0] == 0.0
    assert effect[1] == pytest.approx(t[1])  # the free joint is unaffected by its locked neighbour


def test_max_correction_clips_each_gain() -> None:
    task = IterativeJointLimitAvoidance(np.array([-1.0]), np.array([1.0]), max_correction_rad_s=0.1)
    g = task.joint_velocity(ctx(np.array([-0.859]), np.array([-5.0]), np.eye(1)))
    assert g[0] == pytest.approx(0.1)


def test_coupled_rows_cancel_cross_coupling() -> None:
    """Two joints past their stop points under P = I − aaᵀ/‖a‖²: ViSP's decoupled c_i = t_i/P_ii would
    leave cross terms P_ij c_j; the coupled gains give (P g)_i = t_i exactly for both."""
    task = IterativeJointLimitAvoidance(np.full(3, -1.0), np.full(3, 1.0))
    projector = line_projector(np.array([1.0, 0.9, 0.2]))
    q = np.array([-0.855, 0.853, 0.0])
    qdot = np.array([-1.0, 0.7, 0.3])
    t, _, _ = task.targets(q, qdot)
    effect = projector @ task.joint_velocity(ctx(q, qdot, projector))
    np.testing.assert_allclose(effect[:2], t[:2], rtol=1e-10)
    decoupled = projector @ (t / np.diag(projector) * (np.arange(3) < 2))
    assert abs(decoupled[0] - t[0]) > 0.1  # what the decoupled rule would have got wrong


def test_combines_with_other_tasks() -> None:
    task = IterativeJointLimitAvoidance(np.array([-1.0]), np.array([1.0]))
    c = ctx(np.array([-0.85]), np.array([-1.0]), np.eye(1))
    g = combined_velocity([task, task], c)
    assert g is not None
    assert g[0] == pytest.approx(2 * task.joint_velocity(c)[0])


# ------------------------------------------------------------------------------------------------------
# the safety property
# ------------------------------------------------------------------------------------------------------


def _simulate_and_check(
    task: IterativeJointLimitAvoidance,
    q0: NDArray[np.float64],
    qdot_base: NDArray[np.float64],
    projector: NDArray[np.float64],
    dt_s: float,
    steps: int,
    rng: np.random.Generator,
    jitter: float,
) -> tuple[NDArray[np.bool_], NDArray[np.bool_], NDArray[np.float64]]:
    """Integrate q ← q + dt·(q̇_main + P g) and assert the guarantee of IterativeJointLimitAvoidance:
    a joint for which (a) P_ii ≥ pivot_floor, (b) the free band joints' P block is positive definite and
    (d) dt·|q̇_i| ≤ (1 − x*)·ρρ1Δq_i held at every step so far never leaves [q_l1_min, q_l1_max].
    ((c), no clipping, holds: max_correction_rad_s is infinite.) Returns (guaranteed, reached_band, q_end)."""
    n = q0.shape[0]
    lo, hi = task.critical_min_rad, task.critical_max_rad
    max_step = (1.0 - task.stop_fraction) * task.critical_band_rad
    pivots = np.diag(projector)
    guaranteed = np.ones(n, dtype=bool)
    reached = np.zeros(n, dtype=bool)
    q = q0.copy()
    for _ in range(steps):
        qdot_main = qdot_base + jitter * rng.uniform(-1.0, 1.0, n)
        qdot = qdot_main + projector @ task.joint_velocity(ctx(q, qdot_main, projector))
        band = band_occupancy(q, task.q_min_rad, task.q_max_rad, task.rho)
        free = np.flatnonzero(band & (pivots >= task.pivot_floor))
        coupled_ok = free.size == 0 or np.linalg.eigvalsh(projector[np.ix_(free, free)])[0] > 1e-6
        guaranteed &= (pivots >= task.pivot_floor) & coupled_ok & (dt_s * np.abs(qdot) <= max_step)
        q = q + dt_s * qdot
        reached |= (q < task.activation_min_rad) | (q > task.activation_max_rad)
        crossed = (q < lo - 1e-12) | (q > hi + 1e-12)
        assert not np.any(crossed & guaranteed), (q, lo, hi)
    return guaranteed, reached, q


@settings(max_examples=40, deadline=None)
@given(seed=seeds, n=st.integers(1, 7), use_line_projector=st.booleans(), jitter=st.sampled_from([0.0, 0.5]))
def test_iterative_never_crosses_critical_thresholds(
    seed: int, n: int, use_line_projector: bool, jitter: float
) -> None:
    rng = np.random.default_rng(seed)
    task = make_iterative(rng, n)
    projector = line_projector(rng.normal(size=n)) if use_line_projector and n > 1 else np.eye(n)
    q0 = rng.uniform(task.critical_min_rad, task.critical_max_rad)
    qdot_base = rng.uniform(-1.0, 1.0, n)
    speed = float(np.max(np.abs(qdot_base))) + jitter
    # a step the guarantee allows for the main task alone; corrections may exceed it (then (d) is checked)
    dt_s = 0.5 * (1.0 - task.stop_fraction) * float(np.min(task.critical_band_rad)) / max(speed, 1e-3)
    _simulate_and_check(task, q0, qdot_base, projector, dt_s, 400, rng, jitter)


def test_safety_property_is_not_vacuous() -> None:
    """Deterministic runs in which the main task drives joints into their bands: the conditions hold
    throughout, the joints do enter their bands and they stay inside q_l1 (they settle near q_stop).

    With P = I − aaᵀ/‖a‖² (rank n − 1) at most n − 1 joints can be held at once (the main task's motion
    along a cannot be cancelled, condition (b)): as on a redundant arm, the last joint gets a large range
    so that it absorbs the null-space motion without reaching its own band."""
    for seed in range(10):
        rng = np.random.default_rng(seed)
        n = 6
        task = make_iterative(rng, n, lambda_tune=0.7)
        projector = np.eye(n)
        if seed % 2 == 1:
            q_min, q_max = task.q_min_rad.copy(), task.q_max_rad.copy()
            q_min[-1], q_max[-1] = -100.0, 100.0
            task = IterativeJointLimitAvoidance(q_min, q_max, rho=task.rho, rho1=task.rho1, lambda_tune=0.7)
            a = rng.normal(size=n)
            a[-1] = 2.0
            projector = line_projector(a)
        qdot_base = rng.choice([-1.0, 1.0], n) * rng.uniform(0.3, 1.0, n)
        q0 = (task.activation_min_rad + task.activation_max_rad) / 2
        dt_s = 0.5 * (1.0 - task.stop_fraction) * float(np.min(task.critical_band_rad))
        steps = int(np.max(task.q_max_rad[:-1] - task.q_min_rad[:-1]) / (dt_s * 0.3)) + 200
        guaranteed, reached, q_end = _simulate_and_check(task, q0, qdot_base, projector, dt_s, steps, rng, 0.0)
        driven = slice(None) if seed % 2 == 0 else slice(0, n - 1)
        assert reached[driven].all(), seed
        assert guaranteed[driven].all(), seed
        if seed % 2 == 0:  # P = I and a constant main task: each joint comes to rest at its stop point
            stop = np.where(qdot_base < 0.0, task.stop_min_rad, task.stop_max_rad)
            np.testing.assert_allclose(q_end, stop, atol=1e-6 * float(np.max(task.critical_band_rad)))


def test_weakly_free_joint_gain_is_continuous_at_the_pivot_floor() -> None:
    """Just below and just above P_ii = ε the gain is the same (t/ε): no jump when a joint loses freedom."""
    task = IterativeJointLimitAvoidance(np.full(2, -1.0), np.full(2, 1.0))
    q = np.array([-0.85, 0.0])
    qdot = np.array([-1.0, 0.0])
    t, _, _ = task.targets(q, qdot)
    gains = []
    for pivot in (task.pivot_floor * (1 - 1e-9), task.pivot_floor * (1 + 1e-9)):
        projector = np.diag([pivot, 1.0])
        gains.append(task.joint_velocity(ctx(q, qdot, projector))[0])
    assert gains[0] == pytest.approx(gains[1], rel=1e-6)
    assert gains[0] == pytest.approx(t[0] / task.pivot_floor, rel=1e-6)
