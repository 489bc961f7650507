"""The trajectory table: column access by name, its pandas view, and the recorder's chunks (kept or streamed),
with expectations written by hand (the surviving mutants of trajectory.py they kill: tests/MUTATION.md)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from vsredund.config.docs import SECTIONS
from vsredund.config.fields import describe
from vsredund.metrics import RENAMED_METRICS, compute_metrics, current_metric
from vsredund.record.files import read_trajectory_csv
from vsredund.trajectory import Trajectory, TrajectoryRecorder, column_names, count_indexed, current_column


def _traj(rows=3):
    columns = column_names(2, None)
    data = np.arange(rows * len(columns), dtype=float).reshape(rows, len(columns))
    return Trajectory(columns=columns, data=data, dt_s=0.1, s_star=np.zeros(2), has_secondary=False)


def test_an_unknown_column_is_a_key_error_listing_the_columns():
    # Kills: the message replaced by None, the column list dropped or joined with another separator.
    with pytest.raises(KeyError) as info:
        _traj()["nope"]
    assert info.value.args[0] == f"no column 'nope' (columns: {', '.join(column_names(2, None))})"
    assert info.value.args[0].startswith("no column 'nope' (columns: iteration, time, error_norm, ")


def test_to_pandas_is_indexed_by_the_integer_iteration():
    traj = _traj()
    traj.data[:, 0] = [0.0, 1.0, 2.0]
    frame = traj.to_pandas()
    # Kills: another index, the iteration left as float, the columns renamed or reordered.
    assert frame.index.name == "iteration" and frame.index.dtype.kind == "i" and list(frame.index) == [0, 1, 2]
    assert list(frame.columns) == traj.columns[1:]
    np.testing.assert_array_equal(frame.to_numpy(), traj.data[:, 1:])


def test_block_and_twist_slice_columns_by_name():
    traj = _traj()
    i_e, i_v = traj.columns.index("e_1"), traj.columns.index("main_vx")
    # Kills: block starting at another column than prefix_1
    np.testing.assert_array_equal(traj.block("e", 2), traj.data[:, i_e : i_e + 2])
    np.testing.assert_array_equal(traj.twist("main_"), traj.data[:, i_v : i_v + 6])


class _Sink:
    def __init__(self):
        self.columns, self.chunks = None, []

    def start(self, columns):
        self.columns = columns

    def write(self, rows):
        self.chunks.append(rows.copy())


def _iteration(k):
    """An iteration record whose row is k everywhere it is written (one feature, free camera)."""
    step = SimpleNamespace(
        error_norm=k, switch_weight=k, law_weight=k, projector_weight=k, gain=k, degenerate=False,
        qdot_secondary=np.zeros(6), g=None,
    )  # fmt: skip
    twist = np.full(6, float(k))
    m = SimpleNamespace(s=np.array([float(k)]), q=None)
    return SimpleNamespace(k=k, time_s=k, measurement=m, error=np.array([float(k)]), features=m.s, step=step,
                           twists=(twist, twist, twist), applied=None)  # fmt: skip


def test_rows_beyond_a_chunk_are_kept_in_order_or_streamed_chunk_by_chunk():
    # chunks of 3 rows, 7 iterations: kept, the 7 rows in order; streamed, chunks of 3, 3 and 1 rows and only
    # the last row in memory. Kills: the chunk full test on the chunk's columns instead of its rows.
    kept = TrajectoryRecorder(1, None, chunk_rows=3)
    for k in range(7):
        kept.record(_iteration(k))
    np.testing.assert_array_equal(kept.finish()[:, 0], np.arange(7))
    sink = _Sink()
    streamed = TrajectoryRecorder(1, None, sink=sink, chunk_rows=3)
    for k in range(7):
        streamed.record(_iteration(k))
    last = streamed.finish()
    assert sink.columns == column_names(1, None) and [c.shape[0] for c in sink.chunks] == [3, 3, 1]
    assert last.shape == (1, len(sink.columns)) and last[0, 0] == 6 and streamed.rows == 7


def test_a_streamed_recorder_without_rows_finishes_with_an_empty_table():
    # Kills: the "no row yet" marker initialised to something else than None.
    recorder = TrajectoryRecorder(1, None, sink=_Sink(), chunk_rows=3)
    assert recorder.finish().shape == (0, len(column_names(1, None)))


def test_indexed_columns_count_from_1_with_an_underscore_for_s_e_q_and_qdot():
    # written out by hand: 2 features, 3 joints, an occluder
    columns = column_names(2, 3, occluder=True)
    first_indexed = columns.index("e_1")
    assert columns[first_indexed:] == [
        "e_1", "e_2", "s_1", "s_2", "q_1", "q_2", "q_3", "qdot_1", "qdot_2", "qdot_3", "occlusion_margin_px",
    ]  # fmt: skip
    assert columns[first_indexed - 1] == "sec_wz"
    assert count_indexed(columns, "e") == 2 and count_indexed(columns, "q") == 3 and count_indexed(columns, "x") == 0
    assert count_indexed(["e_1", "e_3"], "e") == 1  # consecutive from 1 only


def test_no_column_is_named_like_a_scenario_key_except_the_gain_it_logs():
    """A column sharing a key's name would be read as that setting (the old e0 column beside [controller]
    e0); the one shared name, `gain`, is that setting's value in effect at the iteration (λ, or the schedule's
    λ(‖e‖) from [controller] gain)."""
    keys = {row.key for section in SECTIONS for row in describe(section)}
    assert keys & set(column_names(8, 7, occluder=True)) == {"gain"}


def test_block_reads_columns_prefix_1_to_prefix_count():
    columns = column_names(1, 2)
    data = np.arange(2 * len(columns), dtype=float).reshape(2, len(columns))
    traj = Trajectory(columns=columns, data=data, dt_s=0.1, s_star=np.zeros(1), has_secondary=False)
    np.testing.assert_array_equal(traj.block("q", 2), data[:, [columns.index("q_1"), columns.index("q_2")]])
    np.testing.assert_array_equal(traj.block("qdot", 2)[:, 1], traj["qdot_2"])
    np.testing.assert_array_equal(traj.block("s", 1)[:, 0], traj["s_1"])


def test_a_trajectory_csv_of_vsredund_0_1_is_read_under_todays_names_with_a_warning(tmp_path):
    old = ["iteration", "time", "e0", "e1", "s0", "s1", "q_1"]
    path = tmp_path / "trajectory.csv"
    path.write_text(",".join(old) + "\n0,0.0,1.0,2.0,3.0,4.0,5.0\n", encoding="utf-8")
    with pytest.warns(FutureWarning) as caught:
        header, data = read_trajectory_csv(path)
    assert header == ["iteration", "time", "e_1", "e_2", "s_1", "s_2", "q_1"]
    np.testing.assert_array_equal(data, [[0.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0]])
    assert len(caught) == 1
    assert str(caught[0].message) == (
        f"{path}: column names of vsredund 0.1.0 read under today's names (e0 → e_1, e1 → e_2, s0 → s_1, … "
        "(4 columns)); re-run the scenario to rewrite the file: this reading goes in the next release"
    )


def test_the_secondary_columns_of_vsredund_0_1_are_read_under_todays_names(tmp_path):
    path = tmp_path / "trajectory.csv"
    path.write_text("iteration,secondary_ratio,secondary_fraction,g_norm\n", encoding="utf-8")
    with pytest.warns(FutureWarning, match="secondary_ratio → pg_norm_ratio, secondary_fraction → pg_along_g"):
        header, _ = read_trajectory_csv(path)
    assert header == ["iteration", "pg_norm_ratio", "pg_along_g", "g_norm"]


def test_every_renamed_name_is_one_a_run_writes():
    """The old → new maps point at columns and metrics that exist (a typo there would read old files wrong)."""
    columns = column_names(8, 7, occluder=True)
    for old in ("e0", "e7", "s0", "s7", "secondary_ratio", "secondary_fraction"):
        assert current_column(old) in columns, old
    assert current_column("e_1") is None and current_column("q_1") is None and current_column("gain") is None
    traj = Trajectory(
        columns=columns, data=np.zeros((1, len(columns))), dt_s=0.1, s_star=np.zeros(8), has_secondary=True
    )
    produced = compute_metrics(traj)
    assert all(current_metric(old) == new and new in produced for old, new in RENAMED_METRICS.items())


def test_a_current_trajectory_csv_is_read_without_a_warning(tmp_path, recwarn):
    columns = column_names(2, None)
    path = tmp_path / "trajectory.csv"
    path.write_text(",".join(columns) + "\n", encoding="utf-8")
    assert read_trajectory_csv(path)[0] == columns
    assert not [w for w in recwarn if issubclass(w.category, FutureWarning)]
