"""Panda joint-limit pair (issue 7): P_e + iterative avoidance vs P_lambda + beta + the same task, same start.

On the Panda J_e (8x7) has rank 6, so P_e keeps one self-motion direction. The assertions are the measured
outcomes documented in the bundled panda-jointlimit-{classic,large}.toml: without avoidance the classical run
stops at joint 7's limit; with it, the self-motion alone keeps joint 7 clear; the large operator keeps it
above the stated bound too and converges, but not further from the limit than P_e does here."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest

from vsredund.build import build_loop
from vsredund.config import parse_scenario, resolve_scenario
from vsredund.metrics import compute_metrics

MARGIN_BOUND_RAD = 0.3  # the bound stated in the bundled panda-jointlimit-large.toml
JOINT7 = 6  # panda_joint7, index in q
Q7_MAX_RAD = 2.8973


def _run_without_joint_limits(name: str):
    path = resolve_scenario(name)
    raw = tomllib.loads(path.read_text(encoding="utf-8"))
    del raw["joint_limits"]
    return build_loop(parse_scenario(raw, str(path), path)).run()


def _q(traj):
    return traj.block("q", 7)


def test_panda_classic_without_avoidance_stops_at_joint7_limit():
    traj = _run_without_joint_limits("panda-jointlimit-classic")
    m = compute_metrics(traj)
    assert not m["converged"]
    assert m["stop_reason"].startswith("joint limit: panda_joint7 would cross its upper limit")
    assert m["stop_reason"].endswith("at iteration 31")
    assert m["min_joint_margin"] < 0.01  # measured 0.006 rad
    assert Q7_MAX_RAD - _q(traj)[:, JOINT7].max() == pytest.approx(m["min_joint_margin"])


def test_panda_classic_self_motion_serves_the_iterative_task(run_scenario):
    """P_e + iterative task: the one self-motion direction keeps joint 7 from rising above its start."""
    traj = run_scenario("panda-jointlimit-classic")
    m = compute_metrics(traj)
    q = _q(traj)
    assert m["converged"] and m["iterations"] == pytest.approx(437, abs=2)
    assert m["min_joint_margin"] == pytest.approx(0.463, abs=0.005)
    assert q[:, JOINT7].max() <= q[0, JOINT7] + 1e-9  # starts 2.434 rad, inside its band (> 2.318)
    assert q[-1, JOINT7] == pytest.approx(2.258, abs=0.005)  # ends outside the band
    assert m["band_iterations"] > 0


def test_panda_large_operator_keeps_joint7_above_the_bound_and_converges(run_scenario):
    traj = run_scenario("panda-jointlimit-large")
    m = compute_metrics(traj)
    q = _q(traj)
    assert m["converged"]
    assert m["min_joint_margin"] > MARGIN_BOUND_RAD  # measured 0.350 rad, at joint 7
    assert int(np.argmin(np.minimum(q - traj.joints.q_min_rad, traj.joints.q_max_rad - q).min(axis=0))) == JOINT7
    assert m["band_iterations"] > 0 and m["secondary_active_iterations"] > 0
    assert m["joint_limit_rho"] == pytest.approx(0.1)


def test_panda_large_operator_is_not_better_than_the_self_motion_here(run_scenario):
    """The honest comparison: on the Panda, for joint 7, P_e + the task keeps the larger margin."""
    classic = compute_metrics(run_scenario("panda-jointlimit-classic"))
    large = compute_metrics(run_scenario("panda-jointlimit-large"))
    assert classic["min_joint_margin"] > large["min_joint_margin"] + 0.1  # 0.463 vs 0.350
    assert classic["iterations"] < large["iterations"]  # 437 vs 538 (the beta schedule is slower)


def test_panda_large_without_avoidance_stops_at_joint7_limit_too():
    """The large operator alone avoids nothing: without [joint_limits] (no secondary task) it stops too."""
    m = compute_metrics(_run_without_joint_limits("panda-jointlimit-large"))
    assert not m["converged"]
    assert m["stop_reason"].startswith("joint limit: panda_joint7 would cross its upper limit")
    assert m["stop_reason"].endswith("at iteration 65")
