"""The shared bands of control/joint_limits/bands.py on small hand-computed cases (milliseconds each).

Each expectation is worked out by hand from the thresholds' definitions in the package docstring
(q_l0_min = q_min + ρΔq, q_l0_max = q_max − ρΔq) with numbers chosen to be exact in binary floating point.
They exist so that a mutant of these functions is killed by a test that costs milliseconds instead of by
the safety simulations of test_joint_limits.py; each comment names the mutations it kills.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from vsredund.control.joint_limits import activation_thresholds, band_occupancy, joint_margin

# q_min = (0, −2), q_max = (8, 2): ranges 8 and 4; with ρ = 0.25 the thresholds are (2, −1) and (6, 1)
Q_MIN = np.array([0.0, -2.0])
Q_MAX = np.array([8.0, 2.0])


def test_activation_thresholds_by_hand() -> None:
    # kills: + ↔ − in either threshold, ρ·Δq → ρ/Δq or ρ + Δq, Δq = q_max + q_min
    low, high = activation_thresholds(Q_MIN, Q_MAX, 0.25)
    assert low.tolist() == [2.0, -1.0]
    assert high.tolist() == [6.0, 1.0]


def test_band_occupancy_is_strict_at_the_thresholds() -> None:
    # exactly on a threshold is still safe; just past it is in the band (kills `<` → `<=`, `>` → `>=`,
    # `|` → `&`, and the lower / upper comparisons swapped)
    on_edges = np.array([[2.0, -1.0], [6.0, 1.0]])
    assert band_occupancy(on_edges, Q_MIN, Q_MAX, 0.25).tolist() == [[False, False], [False, False]]
    inside = np.array([[1.5, 0.0], [4.0, 1.5], [7.0, -1.5]])
    assert band_occupancy(inside, Q_MIN, Q_MAX, 0.25).tolist() == [[True, False], [False, True], [True, True]]
    # beyond a limit counts as in the band
    assert band_occupancy(np.array([-1.0, 3.0]), Q_MIN, Q_MAX, 0.25).tolist() == [True, True]


def test_band_occupancy_keeps_the_shape_of_q() -> None:
    # one configuration → n flags, a run → T×n (kills the ndim test accepting only one of the two)
    assert band_occupancy(np.array([4.0, 0.0]), Q_MIN, Q_MAX, 0.25).shape == (2,)
    assert band_occupancy(np.tile([4.0, 0.0], (3, 1)), Q_MIN, Q_MAX, 0.25).shape == (3, 2)


@pytest.mark.parametrize("rho", [1e-9, 0.4999])
def test_band_occupancy_accepts_rho_inside_the_open_interval(rho: float) -> None:
    # kills the lower bound 0 raised (mutmut's 0.0 → 1.0); the upper one is pinned by the rejecting test
    assert band_occupancy(np.array([4.0, 0.0]), Q_MIN, Q_MAX, rho).tolist() == [False, False]


@pytest.mark.parametrize("rho", [0.0, 0.5, -0.1, math.nan, math.inf])
def test_band_occupancy_rejects_rho_outside_the_open_interval(rho: float) -> None:
    # kills `<` → `<=` at either bound, the `not` dropped, the message's text and interval
    message = f"rho must satisfy 0 < rho < 0.5, got {rho!r}"
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        band_occupancy(np.array([4.0, 0.0]), Q_MIN, Q_MAX, rho)


@pytest.mark.parametrize(
    "q",
    [np.zeros((1, 1, 2)), np.array(0.0), np.zeros(3), np.zeros((2, 3)), np.array([math.nan, 0.0]), [0.0, math.inf]],
)
def test_configurations_are_validated_with_their_shape(q: object) -> None:
    # kills the ndim set (1, 2) changed, `!=` → `==` on the width, the finiteness test dropped or
    # inverted, `or` → `and`, and the message
    shape = np.asarray(q).shape
    message = f"q_rad must be a finite 2-vector or a T×2 array, got shape {shape}"
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        band_occupancy(q, Q_MIN, Q_MAX, 0.25)
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        joint_margin(q, Q_MIN, Q_MAX)


def test_limits_need_a_joint_and_a_strict_order() -> None:
    # kills the empty check dropped or its `== 0` changed (then the message), `<` → `<=` between the limits
    # (q_min = q_max is rejected), and the failing joints and values left out of the message
    with pytest.raises(ValueError, match=r"^q_min_rad and q_max_rad must have at least one joint$"):
        joint_margin(np.zeros(0), np.zeros(0), np.zeros(0))
    expected = (
        "q_min_rad < q_max_rad is required for every joint; it fails for joints [0, 2] "
        "(q_min=[1.0, 3.0], q_max=[1.0, 2.0])"
    )
    with pytest.raises(ValueError, match="^" + re.escape(expected) + "$"):
        joint_margin(np.zeros(3), [1.0, 0.0, 3.0], [1.0, 1.0, 2.0])
    with pytest.raises(ValueError, match=r"^q_max_rad must have 2 components, got 3$"):
        band_occupancy(np.zeros(2), Q_MIN, np.ones(3), 0.25)


def test_joint_margin_is_the_smallest_distance_to_a_limit_over_the_run() -> None:
    # row 0: margins (1, 0.5) to the upper limits; row 1: (0.25 to q_min of joint 0, 3 to q_max of joint 1)
    # → 0.25 overall (kills min ↔ max at either level, the two distances swapped or their signs flipped)
    run = np.array([[7.0, 1.5], [0.25, -1.0]])
    assert joint_margin(run, Q_MIN, Q_MAX) == 0.25
    assert joint_margin(run[0], Q_MIN, Q_MAX) == 0.5
    # beyond a limit: negative, by how far (q_max of joint 1 exceeded by 0.5)
    assert joint_margin(np.array([4.0, 2.5]), Q_MIN, Q_MAX) == -0.5
    assert isinstance(joint_margin(run, Q_MIN, Q_MAX), float)
