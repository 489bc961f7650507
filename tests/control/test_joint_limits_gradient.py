"""The gradient-projection task of control/joint_limits/gradient.py on hand-computed cases (milliseconds).

The cost of Chaumette & Marchand 2001, Sec. II (see the class docstring), worked out by hand: with
q_min = (0, −2), q_max = (2, 2) and ρ = 0.25 the thresholds are (0.5, −1) and (1.5, 1), the ranges (2, 4);
the numbers are exact in binary floating point. These tests kill in milliseconds the mutants that the
property tests of test_joint_limits.py would otherwise reach only after their random examples; each
comment names the mutations it kills.
"""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.control.joint_limits import GradientJointLimitAvoidance
from vsredund.control.projectors import DenseProjector
from vsredund.control.secondary import TaskContext

Q_MIN = np.array([0.0, -2.0])
Q_MAX = np.array([2.0, 2.0])


def task(**kw: float) -> GradientJointLimitAvoidance:
    return GradientJointLimitAvoidance(Q_MIN, Q_MAX, **{"rho": 0.25, "gain_rad_s": 2.0, **kw})


def velocity(t: GradientJointLimitAvoidance, q: list[float]) -> list[float]:
    ctx = TaskContext(q=np.array(q), J_cam=None, qdot_main=np.zeros(2), projection=DenseProjector(np.eye(2)))
    return t.joint_velocity(ctx).tolist()


@pytest.mark.parametrize(
    ("q", "delta"),
    [
        ([0.25, 1.5], [-0.25, 0.5]),  # joint 0 in its lower band, joint 1 in its upper band
        ([1.75, -1.5], [0.25, -0.5]),  # the other way round
        ([-0.5, -3.0], [-1.0, -2.0]),  # both beyond their lower limits: δ keeps growing
        ([1.0, 0.0], [0.0, 0.0]),  # safe
        ([0.5, 1.0], [0.0, 0.0]),  # exactly on the thresholds: still zero
    ],
)
def test_cost_gradient_and_velocity_by_hand(q: list[float], delta: list[float]) -> None:
    # δ_i = q_i − q_l0_min_i below, q_i − q_l0_max_i above; h = ½ Σ δ²/Δq; ∇h = δ/Δq; g = −gain·∇h.
    # Kills: min ↔ max or their 0.0 changed in δ, the thresholds' sides swapped, + → − between the two
    # terms, Δq = q_max + q_min, ½ → 1.5 or dropped, δ² → δ·2, / → *, sum → other reductions, the gain's
    # sign or the gain itself dropped.
    span = [2.0, 4.0]
    t = task()
    expected_gradient = [d / s for d, s in zip(delta, span, strict=True)]
    assert t.gradient(np.array(q)).tolist() == expected_gradient
    assert t.cost(np.array(q)) == 0.5 * sum(d * d / s for d, s in zip(delta, span, strict=True))
    assert velocity(t, q) == [-2.0 * g for g in expected_gradient]


def test_cost_value_written_out() -> None:
    # the first case above with its numbers: ½ (0.25²/2 + 0.5²/4) = ½ (0.03125 + 0.0625)
    assert task().cost(np.array([0.25, 1.5])) == 0.046875
    assert isinstance(task().cost(np.array([0.25, 1.5])), float)


def test_parameters_are_stored_and_defaulted() -> None:
    # kills rho / gain not stored (or stored as another value) after validation, and n
    t = task(rho=0.125, gain_rad_s=3.0)
    assert (t.rho, t.gain_rad_s, t.n) == (0.125, 3.0, 2)
    # the defaults of [joint_limits]: ρ = 0.1, gain 1 rad/s. Range 10 → thresholds 1 and 9; q = 0.5 gives
    # δ = −0.5, ∇h = −0.05, g = +0.05
    d = GradientJointLimitAvoidance(np.array([0.0]), np.array([10.0]))
    assert (d.rho, d.gain_rad_s) == (0.1, 1.0)
    ctx = TaskContext(q=np.array([0.5]), J_cam=None, qdot_main=np.zeros(1), projection=DenseProjector(np.eye(1)))
    assert d.joint_velocity(ctx)[0] == pytest.approx(0.05, rel=1e-12)


def test_parameters_are_stored_as_the_validated_floats() -> None:
    # the constructor keeps [joint_limits]'s coerced values (plain floats), not what it was handed (kills
    # rho / gain_rad_s not written back after validation: a numpy scalar or an int would stay)
    t = GradientJointLimitAvoidance(Q_MIN, Q_MAX, rho=np.float64(0.25), gain_rad_s=2)
    assert (type(t.rho), type(t.gain_rad_s)) == (float, float)
    assert (t.rho, t.gain_rad_s) == (0.25, 2.0)
