"""The trajectory table: column access by name, its pandas view, and the recorder's chunks (kept or streamed),
with expectations written by hand (the surviving mutants of trajectory.py they kill: tests/MUTATION.md)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from vsredund.trajectory import Trajectory, TrajectoryRecorder, column_names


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
    i_e, i_v = traj.columns.index("e0"), traj.columns.index("main_vx")
    # Kills: block's `start` defaulting to 1 (e1 instead of e0)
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
    return SimpleNamespace(k=k, time_s=k, measurement=m, error=np.array([float(k)]), step=step,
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
