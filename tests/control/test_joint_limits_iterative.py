"""The iterative task of control/joint_limits/iterative.py on hand-computed cases (milliseconds each).

Most cases use q_min = 0, q_max = 8, ρ = 0.25, ρ1 = 0.5 and λ_tune = 1, so that every threshold is exact in
binary floating point: activation thresholds q_l0 = 2 and 6, critical band ρρ1Δq = 1 wide, critical
thresholds q_l1 = 1 and 7; the rescaled sigmoid is symmetric about x = ½ (λ_l(½) = ½), so the stop point
(λ_l = 1/(1 + λ_tune) = ½) is the middle of the critical band, 1.5 and 6.5. The expected gains solve the
blended rows of `gains`' docstring by hand. These tests kill in milliseconds the mutants that otherwise
only the safety simulations of test_joint_limits.py see (seconds each); each comment names the mutations
it kills.
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
from numpy.typing import NDArray

from vsredund.control.joint_limits import IterativeJointLimitAvoidance, transition, transition_inverse
from vsredund.control.projectors import DenseProjector
from vsredund.control.secondary import TaskContext


def exact_task(n: int, **kw: float) -> IterativeJointLimitAvoidance:
    params = {"rho": 0.25, "rho1": 0.5, "lambda_tune": 1.0, **kw}
    return IterativeJointLimitAvoidance(np.zeros(n), np.full(n, 8.0), **params)


def visp_transition(x: float) -> float:
    """ViSP's 1/(1 + exp(−12x + 6)) rescaled affinely to 0 at x = 0 and 1 at x = 1 (the docstring's definition)."""

    def s(y: float) -> float:
        return 1.0 / (1.0 + math.exp(-12.0 * y + 6.0))

    return (s(x) - s(0.0)) / (s(1.0) - s(0.0))


def bisect_inverse(value: float) -> float:
    """x in [0, 1] with visp_transition(x) = value, by bisection (monotone)."""
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if visp_transition(mid) < value else (lo, mid)
    return 0.5 * (lo + hi)


# ------------------------------------------------------------------------------------------------------
# the transition
# ------------------------------------------------------------------------------------------------------


@pytest.mark.parametrize("x", [0.0, 0.1, 0.25, 0.5, 0.8, 1.0])
def test_transition_is_the_rescaled_visp_sigmoid(x: float) -> None:
    # kills the steepness, the centre ½, the rescaling's offset or scale, and the clip's bounds
    assert float(transition(np.array(x))) == pytest.approx(visp_transition(x), rel=1e-12, abs=1e-15)


def test_transition_is_clipped_to_the_band() -> None:
    # kills np.clip's bounds changed (x < 0 → 0, x > 1 → 1)
    assert transition(np.array([-3.0, -1e-3, 1.001, 7.0])).tolist() == pytest.approx([0.0, 0.0, 1.0, 1.0], abs=1e-15)


@pytest.mark.parametrize("value", [0.05, 0.3, 0.5, 1.0 / 1.7, 0.9])
def test_transition_inverse_by_bisection(value: float) -> None:
    # kills every arithmetic mutation of transition_inverse (offset ½, log of the odds, steepness, rescaling)
    assert transition_inverse(value) == pytest.approx(bisect_inverse(value), rel=1e-12, abs=1e-12)


# ------------------------------------------------------------------------------------------------------
# thresholds
# ------------------------------------------------------------------------------------------------------


def test_thresholds_by_hand() -> None:
    # kills + ↔ − and * ↔ / in every threshold property, ρ1 dropped from the critical band, the stop points
    # on the wrong side of q_l0, and n
    t = exact_task(2)
    assert t.n == 2
    assert t.span_rad.tolist() == [8.0, 8.0]
    assert t.activation_min_rad.tolist() == [2.0, 2.0]
    assert t.activation_max_rad.tolist() == [6.0, 6.0]
    assert t.critical_band_rad.tolist() == [1.0, 1.0]
    assert t.critical_min_rad.tolist() == [1.0, 1.0]
    assert t.critical_max_rad.tolist() == [7.0, 7.0]
    assert t.stop_fraction == pytest.approx(0.5, abs=1e-12)
    assert t.stop_min_rad == pytest.approx([1.5, 1.5], abs=1e-12)
    assert t.stop_max_rad == pytest.approx([6.5, 6.5], abs=1e-12)


def test_stop_fraction_cancels_the_main_task() -> None:
    # x* solves λ_l(x*) = 1/(1 + λ_tune) (ViSP's default λ_tune = 0.7): kills 1 + λ_tune → 1 − λ_tune, 1/… → 2/…
    t = IterativeJointLimitAvoidance(np.array([-1.0]), np.array([1.0]))
    assert t.stop_fraction == pytest.approx(bisect_inverse(1.0 / 1.7), rel=1e-10)


def test_parameters_are_stored_and_defaulted() -> None:
    # kills each parameter not stored (or stored from another one) after validation, the clip's inf ↔ None
    # conversions, and the ViSP defaults (ρ 0.1, ρ1 0.3, λ_tune 0.7, recovery 1/s, pivot floor 1e-2, no clip)
    t = exact_task(1, recovery_gain_per_s=3.0, pivot_floor=0.05, max_correction_rad_s=0.5)
    assert (t.rho, t.rho1, t.lambda_tune) == (0.25, 0.5, 1.0)
    assert (t.recovery_gain_per_s, t.pivot_floor, t.max_correction_rad_s) == (3.0, 0.05, 0.5)
    d = IterativeJointLimitAvoidance(np.array([-1.0]), np.array([1.0]))
    assert (d.rho, d.rho1, d.lambda_tune, d.recovery_gain_per_s, d.pivot_floor) == (0.1, 0.3, 0.7, 1.0, 1e-2)
    assert d.max_correction_rad_s == math.inf


# ------------------------------------------------------------------------------------------------------
# targets
# ------------------------------------------------------------------------------------------------------

# joint: 0 lower band at depth ½ moving down, 1 upper band at depth ½ moving up, 2 safe, 3 beyond q_l1_min
# (depth 1.5) moving away, 4 exactly on q_l0_min moving down, 5 beyond q_l1_max (depth 1.25) moving up
Q = np.array([1.5, 6.5, 4.0, 0.5, 2.0, 7.25])
QDOT = np.array([-1.0, 3.0, 5.0, 0.5, -1.0, 1.0])
# t = −(1 + λ_tune)·λ_l·u − side·recovery·overshoot with λ_tune = 1, recovery 2/s:
#   0: −2·½·(−1) = 1;  1: −2·½·3 = −3;  2, 4: 0;  3: u = 0, −(−1)·2·0.5 = 1;  5: −2·1·1 − 1·2·0.25 = −2.5
T_EXPECTED = [1.0, -3.0, 0.0, 1.0, 0.0, -2.5]


def test_targets_by_hand() -> None:
    # kills the sides (strict at q_l0, their signs), the depth (max ↔ min, the band's width), λ_l outside
    # the bands, the sign test on u (`>` → `>=`, u wired to 0 or to q̇ regardless), 1 + λ_tune, the
    # overshoot (depth − 1, its floor 0, in rad) and the recovery term's sign and gain
    t = exact_task(6, recovery_gain_per_s=2.0)
    target, lam_l, side = t.targets(Q, QDOT)
    assert side.tolist() == [-1.0, 1.0, 0.0, -1.0, 0.0, 1.0]
    assert lam_l == pytest.approx([0.5, 0.5, 0.0, 1.0, 0.0, 1.0], abs=1e-12)
    assert target == pytest.approx(T_EXPECTED, abs=1e-12)


def test_target_at_a_quarter_of_the_band() -> None:
    # λ_l off the symmetric point, so a mutant of the depth scale cannot hide behind λ_l(½) = ½:
    # q = 1.75 is a quarter into the lower critical band
    t = exact_task(1)
    target, lam_l, _ = t.targets(np.array([1.75]), np.array([-2.0]))
    assert lam_l[0] == pytest.approx(visp_transition(0.25), rel=1e-12)
    assert target[0] == pytest.approx(-2.0 * visp_transition(0.25) * -2.0, rel=1e-12)


def test_joint_velocity_under_the_identity_is_the_target() -> None:
    # P = I: every row reads c_i = t_i whatever its blend weight (kills q / q̇_main / P wired from the wrong
    # field of the context, and the targets' and gains' results swapped)
    t = exact_task(6, recovery_gain_per_s=2.0)
    ctx = TaskContext(q=Q, J_cam=None, qdot_main=QDOT, projection=DenseProjector(np.eye(6)))
    assert t.joint_velocity(ctx) == pytest.approx(T_EXPECTED, abs=1e-12)


# ------------------------------------------------------------------------------------------------------
# gains: the blended rows  w_i·(P_FF c_F)_i + (1 − w_i)·P_ii·c_i = t_i − (P_FL c_L)_i, w = min(1, λ_l(1 + λ_tune))
# ------------------------------------------------------------------------------------------------------

P_SYM = np.array([[1.0, 0.5], [0.5, 1.0]])


def gains(
    t: IterativeJointLimitAvoidance, target: list[float], lam: list[float], p: NDArray[np.float64]
) -> list[float]:
    return t.gains(np.array(target), np.array(lam), p).tolist()


def test_no_band_joint_no_gain() -> None:
    assert gains(exact_task(2), [0.0, 0.0], [0.0, 0.0], P_SYM) == [0.0, 0.0]


def test_outside_the_band_no_gain_even_with_a_target() -> None:
    # the band is λ_l > 0: a joint with λ_l = 0 gets no row and no gain (kills `>` → `>=`)
    assert gains(exact_task(2), [1.0, 0.0], [0.0, 0.5], np.eye(2)) == [0.0, 0.0]


def test_partly_coupled_rows() -> None:
    # λ_l = 0.2 → w = 0.4: rows [[1, 0.2], [0.2, 1]]·c = (1, 0) → c = (1, −0.2)/0.96
    # (kills w's 1 + λ_tune, 1 − w → 1 + w, the two terms of m swapped, P_ii taken from the wrong axis)
    assert gains(exact_task(2), [1.0, 0.0], [0.2, 0.2], P_SYM) == pytest.approx([1 / 0.96, -0.2 / 0.96], rel=1e-12)


def test_fully_coupled_rows_from_the_stop_point_on() -> None:
    # λ_l = 0.8 → w = min(1, 1.6) = 1: P·c = (1, 0) → c = (4/3, −2/3) (kills min → max, the cap 1 changed)
    assert gains(exact_task(2), [1.0, 0.0], [0.8, 0.8], P_SYM) == pytest.approx([4 / 3, -2 / 3], rel=1e-12)


def test_not_free_joint_is_pivot_scaled_and_moved_to_the_right_hand_side() -> None:
    # P_00 = 0.005 < ε = 0.01: c_0 = t_0·P_00/ε² = 0.1·0.005/1e-4 = 5; joint 1 (w = 1): c_1 = 0.3 − 0.2·5 = −0.7
    # (kills the floor's comparison, the pivot's scaling, ε² → 2ε, the locked contribution's sign or its
    # rows / columns swapped, and the free / locked sets exchanged)
    p = np.array([[0.005, 0.2], [0.2, 1.0]])
    assert gains(exact_task(2), [0.1, 0.3], [0.5, 0.5], p) == pytest.approx([5.0, -0.7], rel=1e-12)


def test_negative_pivot_gives_no_gain() -> None:
    # a (numerically) negative P_ii is clamped to 0 before scaling (kills the clamp's 0.0 → 1.0, max → min)
    p = np.array([[-0.003, 0.0], [0.0, 1.0]])
    assert gains(exact_task(2), [0.1, 0.0], [0.5, 0.0], p) == [0.0, 0.0]


def test_pivot_exactly_at_the_floor_is_free() -> None:
    # P_00 = ε: free (≥), so it gets a coupled row: 0.01c_0 + 0.005c_1 = 0.02, 0.005c_0 + c_1 = 0
    # → c_0 = 0.02/0.009975; locked would give c_0 = 0.02·0.01/1e-4 = 2 and c_1 = −0.01 (kills `>=` → `>`)
    p = np.array([[0.01, 0.005], [0.005, 1.0]])
    c0 = 0.02 / 0.009975
    assert gains(exact_task(2), [0.02, 0.0], [1.0, 1.0], p) == pytest.approx([c0, -0.005 * c0], rel=1e-9)


def test_gains_are_clipped_symmetrically() -> None:
    # the fully coupled case clipped at 0.5 rad/s: (4/3, −2/3) → (0.5, −0.5) (kills either bound's sign)
    t = exact_task(2, max_correction_rad_s=0.5)
    assert gains(t, [1.0, 0.0], [0.8, 0.8], P_SYM) == [0.5, -0.5]


# ------------------------------------------------------------------------------------------------------
# survivors of the first mutation run (tests/MUTATION.md), each killed here
# ------------------------------------------------------------------------------------------------------


def test_side_is_strict_at_both_activation_thresholds() -> None:
    # exactly on q_l0_max (6) the joint is outside the band, side 0, as on q_l0_min (kills `>` → `>=`)
    _, lam_l, side = exact_task(2).targets(np.array([2.0, 6.0]), np.array([-1.0, 1.0]))
    assert side.tolist() == [0.0, 0.0]
    assert lam_l.tolist() == [0.0, 0.0]


def test_recovery_is_proportional_to_the_overshoot_in_rad() -> None:
    # a critical band 0.25 rad wide (range 2, ρ = 0.25, ρ1 = 0.5): q_l0_min = −0.5, q_l1_min = −0.75.
    # q = −1.25 is 0.5 rad beyond q_l1 (depth 3), moving away: t = recovery·0.5 = 1.5 rad/s with 3/s
    # (kills the overshoot divided by the band's width instead of multiplied: 8 rad/s)
    t = IterativeJointLimitAvoidance(np.array([-1.0]), np.array([1.0]), rho=0.25, rho1=0.5, recovery_gain_per_s=3.0)
    target, _, _ = t.targets(np.array([-1.25]), np.array([0.5]))
    assert target[0] == pytest.approx(1.5, rel=1e-12)


def test_a_joint_at_rest_in_its_band_raises_no_numpy_warning() -> None:
    # q̇_main = 0 is ordinary (the first iteration, a converged main task): the sign test must not divide
    # by it (kills side·q̇ → side/q̇, which warns "divide by zero" / "invalid value")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        target, _, _ = exact_task(2).targets(np.array([1.5, 4.0]), np.zeros(2))
    assert target.tolist() == [0.0, 0.0]


def test_parameters_are_stored_as_the_validated_floats() -> None:
    # the constructor keeps [joint_limits]'s coerced values (plain floats), not what it was handed: ints and
    # numpy scalars come back as float (kills each of the six parameters not written back after validation)
    t = IterativeJointLimitAvoidance(
        np.zeros(1),
        np.ones(1),
        rho=np.float64(0.25),
        rho1=np.float64(0.5),
        lambda_tune=1,
        recovery_gain_per_s=3,
        pivot_floor=np.float64(0.05),
        max_correction_rad_s=2,
    )
    names = ("rho", "rho1", "lambda_tune", "recovery_gain_per_s", "pivot_floor", "max_correction_rad_s")
    assert [type(getattr(t, name)) for name in names] == [float] * 6
    assert [getattr(t, name) for name in names] == [0.25, 0.5, 1.0, 3.0, 0.05, 2.0]


def _context(qdot_main: NDArray[np.float64], projector: NDArray[np.float64]) -> TaskContext:
    return TaskContext(q=np.array([1.5, 4.0]), J_cam=None, qdot_main=qdot_main, projection=DenseProjector(projector))


@pytest.mark.parametrize(
    ("qdot_main", "projector", "message"),
    [
        (np.zeros(3), np.eye(2), "ctx.qdot_main must have 2 components, got 3"),
        (np.array([0.0, math.nan]), np.eye(2), "ctx.qdot_main must be finite, got [ 0. nan]"),
        (np.zeros(2), np.zeros((3, 2)), "ctx.projector must have 2 rows, got shape (3, 2)"),
        (np.zeros(2), np.zeros((2, 3)), "ctx.projector must have 2 columns, got shape (2, 3)"),
        (np.zeros(2), np.zeros(2), "ctx.projector must be a 2-D matrix, got an array of shape (2,)"),
    ],
)
def test_context_is_validated_with_its_field_names(
    qdot_main: NDArray[np.float64], projector: NDArray[np.float64], message: str
) -> None:
    # kills the names and sizes handed to as_vector / as_matrix (None, dropped, shifted, misspelt): a
    # size-3 q̇_main or a 3×2 / 2×3 P would otherwise pass or fail later with numpy's broadcast error
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        exact_task(2).joint_velocity(_context(qdot_main, projector))
