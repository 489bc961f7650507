"""The run's metrics from a trajectory written by hand: every value below is read off the four rows, not
taken from a scenario run (the surviving mutants of metrics.py they kill: tests/MUTATION.md)."""

from __future__ import annotations

import numpy as np
import pytest

from vsredund.metrics import RowSummary, compute_metrics
from vsredund.plant import JointInfo
from vsredund.trajectory import Trajectory, column_names

# two joints with limits [−1, 1] and [−2, 2] rad; with ρ = 0.1 the bands are |q_1| > 0.8 and |q_2| > 1.6
JOINTS = JointInfo(("j1", "j2"), np.array([-1.0, -2.0]), np.array([1.0, 2.0]), np.array([1.0, 1.0]))
COLUMNS = column_names(1, 2)


def _rows():
    data = np.zeros((4, len(COLUMNS)))

    def put(name, values):
        data[:, COLUMNS.index(name)] = values

    put("error_norm", [0.5, 0.05, 0.3, 0.1])  # first 0.5, smallest 0.05, last 0.1
    put("projector_weight", [0.5, 0.6, 1.0, 0.0])  # > 0.5 in rows 1 and 2 (0.5 itself does not count)
    put("pg_norm_ratio", [0.1, 0.2, 0.3, 0.4])  # mean 0.25
    put("fallback", [0, 1, 1, 0])
    put("vx", [0, 3, 0, 0])
    put("vy", [0, 4, 0, 1])  # ‖v‖ = 5 in row 1
    put("wz", [0, 0, 2, 0])  # ‖ω‖ = 2 in row 2
    put("wx", [1, 0, 0, 0])  # ‖ω‖ = 1 in row 0: ‖ω‖ is over wx…wz, ‖v‖ over vx…vz only
    put("q_1", [0.0, 0.9, 0.0, 0.0])  # row 1: 0.1 rad from q_max_1, inside its band
    put("q_2", [0.0, 0.0, -1.7, 0.0])  # row 2: 0.3 rad from q_min_2, inside its band
    return data


def _trajectory(**kwargs):
    base = {"dt_s": 0.1, "s_star": np.zeros(1), "has_secondary": True, "converged": True, "joints": JOINTS}
    return Trajectory(columns=COLUMNS, data=_rows(), **{"band_rho": 0.1, **base, **kwargs})


EXPECTED = {
    "iterations": 4,
    "final_error_norm": 0.1,
    "min_error_norm": 0.05,
    "initial_error_norm": 0.5,
    "secondary_active_iterations": 2,
    "secondary_share": 0.25,
    "max_speed": 5.0,
    "max_angular_speed": 2.0,
    "fallback_iterations": 2,
    "joint_limit_rho": 0.1,
    "band_iterations": 2,
    "taught_error_px": 0.3,
}


def _check(m):
    assert {k: m[k] for k in EXPECTED} == pytest.approx(EXPECTED)
    assert m["stop_reason"] is None and m["events"] == ["e"] and m["converged"] is True
    assert m["min_joint_margin"] == pytest.approx(0.1, abs=1e-15)


def test_metrics_of_four_rows_read_off_by_hand():
    _check(compute_metrics(_trajectory(events=["e"], extra_metrics={"taught_error_px": 0.3})))


def test_chunks_give_the_same_reductions_as_the_whole_run():
    # The streamed run's summary, fed in chunks of 2, 0 and 2 rows (an empty chunk changes nothing); each
    # non-empty chunk holds one active, one fallback and one band row. Kills: the first error / minimum
    # taken from a later chunk, counts (`+=` → `=`) or maxima not accumulated over the chunks.
    summary = RowSummary(COLUMNS, JOINTS, 0.1)
    assert summary.secondary_share() == 0.0  # no rows yet. Kills: the mean of no ratios, or 1.0 for it
    rows = _rows()
    for chunk in (rows[:2], rows[2:2], rows[2:]):
        summary.update(chunk)
    _check(compute_metrics(_trajectory(events=["e"], extra_metrics={"taught_error_px": 0.3}, summary=summary)))


def test_without_a_secondary_task_nothing_counts_as_secondary_and_without_a_band_no_band_metrics():
    m = compute_metrics(_trajectory(has_secondary=False, band_rho=None))
    assert m["secondary_active_iterations"] == 0 and m["secondary_share"] == 0.0
    assert "joint_limit_rho" not in m and "band_iterations" not in m and "min_joint_margin" in m


def test_a_run_without_rows_has_no_error_values_and_no_margin():
    traj = _trajectory(converged=False, stop_reason="target lost at iteration 0")
    traj.data = traj.data[:0]
    m = compute_metrics(traj)
    assert m["iterations"] == 0 and m["secondary_share"] == 0.0 and m["stop_reason"] == traj.stop_reason
    assert m["final_error_norm"] is None and m["min_error_norm"] is None and m["initial_error_norm"] is None
    assert "min_joint_margin" not in m and "band_iterations" not in m and m["joint_limit_rho"] == 0.1
