"""The obstacle task's gains (control/obstacles.py) computed by hand on small cases: the coupled rows, a pair
exactly at the pivot floor, a locked pair's pivot-scaled gain and its effect on a free pair, a geom that no
joint moves, min_distance, and every bad input refused by name. Written for the mutation run
(tests/MUTATION.md): each test names the mutants of ``velocity_for`` (or of the function it calls) it kills.

The cases put every pair below d_critical with q̇_main = 0 and no drift: then λ_l = 1 (w = 1, the exact
coupled rows) and the target is only the recovery term t_i = recovery_gain·(d_critical − d_i), so the
expectation is plain arithmetic on the docstring's definitions, with no sigmoid to evaluate."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.typing import NDArray

from vsredund.control.obstacles import ObstacleAvoidance, min_distance
from vsredund.control.projectors import DenseProjector
from vsredund.control.secondary import Proximity, TaskContext

D_SAFE, D_CRIT = 0.08, 0.03
P_XY = np.diag([1.0, 1.0, 0.0])  # a projector that lets joints 0 and 1 through and blocks joint 2


def ctx(
    d: NDArray[np.float64],
    A: NDArray[np.float64],
    P: NDArray[np.float64],
    qdot_main: NDArray[np.float64] | None = None,
    drift: NDArray[np.float64] | None = None,
) -> TaskContext:
    prox = Proximity(distance_m=d, distance_jacobian=A, drift_m_s=np.zeros(d.shape[0]) if drift is None else drift)
    qdot = np.zeros(A.shape[1]) if qdot_main is None else qdot_main
    return TaskContext(q=np.zeros(A.shape[1]), J_cam=None, qdot_main=qdot, projection=DenseProjector(P), proximity=prox)


def test_coupled_rows_give_every_pair_exactly_its_target() -> None:
    """Two coupled pairs past the stop point: A·P·g = t. a_1 = (1, 0, 1), a_2 = (1, 1, 0) under P_XY:
    M = [[1, 1], [1, 2]], t = (0.01, 0.02), c = M⁻¹t = (0, 0.01), g = 0.01·a_2. Pair 1's pivot
    M_11/‖a_1‖² = 1/2 is exactly the floor chosen here: "≥ floor" is free (kills velocity_for 91, `>=` → `>`,
    which would give it the decoupled gain t_1/M_11 = 0.01 and g = (0.015, 0.005, 0.01))."""
    A = np.array([[1.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    task = ObstacleAvoidance(D_SAFE, D_CRIT, pivot_floor=0.5)
    g = task.joint_velocity(ctx(np.array([0.02, 0.01]), A, P_XY))
    t = np.array([D_CRIT - 0.02, D_CRIT - 0.01])
    np.testing.assert_allclose(A @ P_XY @ g, t, rtol=1e-12)
    np.testing.assert_allclose(g, [0.01, 0.01, 0.0], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("d2", [0.01, 0.1])  # the free pair in the band and out of it
def test_a_locked_pair_gets_the_pivot_scaled_gain_and_the_free_pair_accounts_for_it(d2: float) -> None:
    """Pair 1, a_1 = (0, 1, 2): M_11 = 1, ‖a_1‖² = 5, pivot 1/5 below the floor 1/2: locked, gain
    c_1 = t_1·p/(ε²‖a_1‖²) = t_1·0.2/(0.25·5) = 0.16·t_1. Pair 2, a_2 = (1, 1, 0): pivot 1, free, M_21 = 1: in
    the band it solves M_22·c_2 = t_2 − M_21·c_1; outside the band (d = 0.1 > d_safe) it is not a pair of the
    task at all and g = c_1·a_1. Kills velocity_for 88 (pivot M_ii·‖a_i‖²: free), 97 and 104 (the gain's
    denominator), 73, 75, 77 (every pair active: the pair outside the band would get c_2 = −M_21·c_1/M_22)."""
    A = np.array([[0.0, 1.0, 2.0], [1.0, 1.0, 0.0]])
    task = ObstacleAvoidance(D_SAFE, D_CRIT, pivot_floor=0.5)
    g = task.joint_velocity(ctx(np.array([0.02, d2]), A, P_XY))
    c1 = 0.16 * (D_CRIT - 0.02)
    c2 = (D_CRIT - d2 - 1.0 * c1) / 2.0 if d2 < D_SAFE else 0.0
    np.testing.assert_allclose(g, c1 * A[0] + c2 * A[1], rtol=1e-12, atol=1e-15)


def test_a_geom_that_no_joint_moves_is_ignored() -> None:
    """a_i = 0 (the base near an obstacle): nothing can help it, so it is dropped, not turned into 0/0.
    Kills velocity_for 78 (`&=` → `|=`) and 79 (`> 0` → `>= 0`): both keep it and g becomes nan."""
    A = np.array([[1.0, 1.0, 0.0], [0.0, 0.0, 0.0]])
    task = ObstacleAvoidance(D_SAFE, D_CRIT)
    with np.errstate(all="ignore"):  # the mutants' 0/0 must surface as a wrong g, not as a warning
        g = task.joint_velocity(ctx(np.array([0.02, 0.01]), A, P_XY))
        g_alone = task.joint_velocity(ctx(np.array([0.02]), A[:1], P_XY))
    np.testing.assert_allclose(g_alone, (D_CRIT - 0.02) / 2.0 * A[0], rtol=1e-12)  # single pair: c = t/M_11
    np.testing.assert_array_equal(g, g_alone)


def test_min_distance() -> None:
    """Kills min_distance 3, 4 (the empty test) and 5 (the value)."""
    assert min_distance(None) is None
    assert min_distance(Proximity(np.zeros(0), np.zeros((0, 3)), np.zeros(0))) is None
    assert min_distance(Proximity(np.array([0.25]), np.zeros((1, 3)), np.zeros(1))) == 0.25
    assert min_distance(Proximity(np.array([0.5, -0.01, 0.2]), np.zeros((3, 3)), np.zeros(3))) == -0.01


A_OK = np.array([[1.0, 1.0, 0.0]])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"qdot_main": np.zeros((1, 3))}, r"^ctx\.qdot_main must be a 1-D vector"),  # velocity_for 3, 6, 7
        ({"d": np.array([[0.02]])}, r"^proximity\.distance_m must be a 1-D vector"),  # 20, 23, 24
        ({"A": np.ones((2, 3))}, r"^proximity\.distance_jacobian must have 1 rows"),  # 16, 27, 28, 34, 35
        ({"A": np.ones((1, 4)), "qdot_main": np.zeros(3)}, r"^proximity\.distance_jacobian must have 3 col"),  # 29, 33
        ({"drift": np.zeros(2)}, r"^proximity\.drift_m_s must have 1 components"),  # 38, 39, 41–44
        ({"P": np.eye(4)[:, :3]}, r"^ctx\.projector must have 3 rows"),  # 47, 48, 51, 54, 55
        ({"P": np.eye(4)[:3]}, r"^ctx\.projector must have 3 columns"),  # 49, 52, 53
    ],
)
def test_bad_inputs_are_refused_by_name(kwargs, message) -> None:
    args = {"d": np.array([0.02]), "A": A_OK, "P": np.eye(3), **kwargs}
    with pytest.raises(ValueError, match=message):
        ObstacleAvoidance(D_SAFE, D_CRIT).joint_velocity(ctx(**args))


def visp_lambda(x: float) -> float:
    """λ_l(x) from its definition: ViSP's sigmoid 1/(1 + exp(−12x + 6)) rescaled to 0 at x = 0 and 1 at x = 1."""

    def sig(z: float) -> float:
        return 1.0 / (1.0 + np.exp(-12.0 * z + 6.0))

    return (sig(x) - sig(0.0)) / (sig(1.0) - sig(0.0))


def test_pairs_entering_the_band_solve_the_blended_rows() -> None:
    """Two coupled pairs between d_safe and the stop point (depths 0.2 and 0.3, w_i = 1.7·λ_l,i < 1): the gains
    solve w_i·(M c)_i + (1 − w_i)·M_ii·c_i = t_i with t_i = 1.7·λ_l,i·0.1 (u_i = −0.1 m/s). c is read back
    from g = Aᵀc (A has independent rows). Kills velocity_for 118 (w with 2 + λ_tune)."""
    A = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    M = A @ A.T  # P = I
    d = np.array([D_SAFE - 0.2 * (D_SAFE - D_CRIT), D_SAFE - 0.3 * (D_SAFE - D_CRIT)])
    g = ObstacleAvoidance(D_SAFE, D_CRIT).joint_velocity(ctx(d, A, np.eye(3), qdot_main=np.array([-0.1, 0.0, 0.0])))
    c = np.linalg.lstsq(A.T, g, rcond=None)[0]
    np.testing.assert_allclose(A.T @ c, g, atol=1e-15)
    lam = np.array([visp_lambda(0.2), visp_lambda(0.3)])
    w, t = 1.7 * lam, 1.7 * lam * 0.1
    assert np.all(w < 1.0)
    np.testing.assert_allclose(w * (M @ c) + (1.0 - w) * np.diag(M) * c, t, rtol=1e-9)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"d_safe_m": 0.05, "d_critical_m": 0.05}, r"^0 < d_critical_m < d_safe_m < inf"),  # __post_init__ 7
        ({"d_safe_m": np.inf, "d_critical_m": 0.05}, r"^0 < d_critical_m < d_safe_m < inf"),  # 8
        ({"recovery_gain_per_s": 0.0}, r"^recovery_gain_per_s must be > 0, got 0\.0"),  # 19, 21
        ({"pivot_floor": 0.0}, r"^pivot_floor must satisfy 0 < pivot_floor < 1"),  # 24
    ],
)
def test_bad_parameters_are_refused_at_their_boundary(kwargs, message) -> None:
    with pytest.raises(ValueError, match=message):
        ObstacleAvoidance(**{"d_safe_m": D_SAFE, "d_critical_m": D_CRIT, **kwargs})


def test_lambda_tune_one_is_allowed() -> None:
    """0 < λ_tune ≤ 1: λ_tune = 1 (reverse the approach at full speed past the stop point) is valid (kills
    __post_init__ 14); its stop point is where λ_l = 1/2, the middle of the band (the sigmoid's symmetry)."""
    task = ObstacleAvoidance(D_SAFE, D_CRIT, lambda_tune=1.0)
    assert task.stop_fraction == pytest.approx(0.5)
    assert visp_lambda(0.5) == pytest.approx(0.5)
