"""The trajectory table: column access by name, its pandas view, and the recorder's chunks (kept or streamed),
with expectations written by hand (the surviving mutants of trajectory.py they kill: tests/MUTATION.md)."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from vsredund.trajectory import Trajectory, column_names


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
    pytest.importorskip("pandas", reason="pandas is an optional dependency")
    traj = _traj()
    traj.data[:, 0] = [0.0, 1.0, 2.0]
    frame = traj.to_pandas()
    # Kills: another index, the iteration left as float, the columns renamed or reordered.
    assert frame.index.name == "iteration" and frame.index.dtype.kind == "i" and list(frame.index) == [0, 1, 2]
    assert list(frame.columns) == traj.columns[1:]
    np.testing.assert_array_equal(frame.to_numpy(), traj.data[:, 1:])


def test_to_pandas_without_pandas_says_how_to_get_it(monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` now raises ImportError
    with pytest.raises(ImportError, match=r"^Trajectory\.to_pandas\(\) needs pandas: pip install pandas$"):
        _traj().to_pandas()


def test_block_and_twist_slice_columns_by_name():
    traj = _traj()
    i_e, i_v = traj.columns.index("e0"), traj.columns.index("main_vx")
    # Kills: block's `start` defaulting to 1 (e1 instead of e0)
    np.testing.assert_array_equal(traj.block("e", 2), traj.data[:, i_e : i_e + 2])
    np.testing.assert_array_equal(traj.twist("main_"), traj.data[:, i_v : i_v + 6])
