"""The claims of section VI of Marey & Chaumette (ICRA 2010), as tests on the named scenarios."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from vsredund.build import build_loop
from vsredund.config import load_scenario, resolve_scenario
from vsredund.metrics import compute_metrics

TOL = 1e-4


def _metrics(run_scenario, name):
    return compute_metrics(run_scenario(name))


def _sign_changes(x: np.ndarray) -> int:
    return int(np.count_nonzero(np.diff(np.sign(x[np.abs(x) > 1e-12])) != 0))


@pytest.mark.parametrize("name", ["paper-case1b", "paper-case1c", "paper-case1e"])
def test_case1_switched_classic_and_beta_converge(run_scenario, name):
    m = _metrics(run_scenario, name)
    assert m["converged"] and m["final_error_norm"] < TOL


def test_case1a_norm_law_does_not_settle_near_zero(run_scenario):
    traj = run_scenario("paper-case1a")
    m = compute_metrics(traj)
    assert not m["converged"]
    e = traj.column("error_norm")
    # While ||e|| is large the norm law decreases it like exp(−λt) (Fig. 2a) ...
    assert e[100] < 0.4 * np.exp(-0.5 * 0.04 * 100) * 1.5
    # ... but near zero it chatters: the camera velocity flips sign almost every iteration and ||e||
    # no longer decays at rate λ (over the last 1000 iterations it would fall by e^-20).
    tail = traj.twist()[-500:]
    assert _sign_changes(tail[:, 0]) > 100
    assert e[-1] > 0.1 * e[-1000] and e[-1] > 10 * TOL


def test_case1d_error_norm_gain_is_far_slower(run_scenario):
    slow, classic = run_scenario("paper-case1d"), run_scenario("paper-case1c")
    assert not slow.converged
    # after as many iterations as the classical law needed, case 1d is still orders of magnitude away
    k = len(classic) - 1
    assert slow.column("error_norm")[k] > 100 * classic.column("error_norm")[k]


def test_case2_classic_projector_realises_no_secondary_motion(run_scenario):
    with_g, without_g = run_scenario("paper-case2-classic"), run_scenario("paper-case1c")
    assert np.max(np.abs(with_g.twist("sec_"))) < 1e-12  # full-rank J: P_e = 0
    np.testing.assert_allclose(with_g.column("error_norm"), without_g.column("error_norm"), rtol=1e-9)


def test_case2a_norm_projector_all_along_does_not_settle(run_scenario):
    traj = run_scenario("paper-case2a")
    m = compute_metrics(traj)
    assert not m["converged"]
    assert m["min_error_norm"] > 10 * TOL
    assert _sign_changes(traj.twist()[-500:, 1]) > 100  # the oscillation of Fig. 3a


@pytest.mark.parametrize(("switched", "beta"), [("paper-case2b", "paper-case2c"), ("paper-case3d", "paper-case3e")])
def test_switched_schemes_converge_and_realise_the_secondary_task(run_scenario, switched, beta):
    for name in (switched, beta):
        traj = run_scenario(name)
        m = compute_metrics(traj)
        assert m["converged"], name
        large = traj.column("error_norm") > 0.3  # above e1: P_lambda = P_||e||
        assert large.sum() >= 10
        # most of g goes through while ||e|| is large (P_e would pass none of it: full-rank J)
        assert traj.column("pg_norm_ratio")[large].mean() > 0.5, name
        assert np.max(np.abs(traj.twist("sec_")[-50:])) < 1e-6  # back to P_e = 0 at the end
    # eq 31 (beta) keeps the secondary task active for many more iterations than eq 29
    active_29 = compute_metrics(run_scenario(switched))["secondary_active_iterations"]
    active_31 = compute_metrics(run_scenario(beta))["secondary_active_iterations"]
    assert active_31 > 2 * active_29 > 0


def test_case2b_secondary_motion_is_along_x_while_large(run_scenario):
    traj = run_scenario("paper-case2b")
    sec = traj.twist("sec_")
    assert sec[0, 0] > 0.05  # 10 cm/s requested along x, most of it realised at the start


def test_eq29_secondary_task_leaves_error_norm_unchanged_to_first_order():
    """One step from the same state with and without g: the ||e|| change differs by O(dt²)."""
    scenario = load_scenario(resolve_scenario("paper-case3d"))

    def delta_norm(dt, with_g):
        loop = build_loop(scenario)
        if not with_g:
            loop.controller.tasks = ()
        m = loop.plant.measure()
        from vsredund.vision.features import interaction_matrix

        e0 = m.s - loop.task.s_star
        step = loop.controller.compute(e0, interaction_matrix(m.s, m.Z))
        loop.plant.apply(step.qdot, dt)
        return np.linalg.norm(loop.plant.measure().s - loop.task.s_star) - np.linalg.norm(e0)

    gaps = [abs(delta_norm(dt, True) - delta_norm(dt, False)) for dt in (0.02, 0.01, 0.005)]
    # the secondary motion is first-order invisible: halving dt divides the gap by ~4 (second order)
    for big, small in itertools.pairwise(gaps):
        assert 3.0 < big / small < 5.0
    assert gaps[-1] < 1e-4
