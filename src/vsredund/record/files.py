"""trajectory.csv and metrics.json. Written atomically (temporary file, then rename) so that an
interrupted run never leaves a half-written file that looks complete."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from vsredund.trajectory import Trajectory

__all__ = [
    "FIGURE_FILE",
    "METRICS_FILE",
    "RUN_FILES",
    "TRAJECTORY_FILE",
    "clear_run_files",
    "read_trajectory_csv",
    "trajectory_csv",
    "write_run",
]

TRAJECTORY_FILE, METRICS_FILE, FIGURE_FILE = "trajectory.csv", "metrics.json", "figure.png"
RUN_FILES = (TRAJECTORY_FILE, METRICS_FILE, FIGURE_FILE)  # every file a run writes in its folder


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _csv_lines(rows: np.ndarray) -> str:
    """Rows as CSV lines: integers for `iteration`, full float64 precision (repr) elsewhere."""
    return "".join(",".join([str(int(row[0])), *(repr(float(x)) for x in row[1:])]) + "\n" for row in rows)


def trajectory_csv(traj: Trajectory) -> str:
    """One row per iteration; integers for `iteration`, full float64 precision (repr) elsewhere."""
    return ",".join(traj.columns) + "\n" + _csv_lines(traj.data)


class TrajectoryCsvStream:
    """A :class:`vsredund.trajectory.RowSink` writing trajectory.csv chunk by chunk, in the byte format of
    :func:`trajectory_csv`. The rows go to ``trajectory.csv.tmp``, renamed to trajectory.csv by
    :meth:`close` (a finished or interrupted run): a killed process leaves no file that looks complete."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self._tmp = path.with_name(path.name + ".tmp")
        self._file: TextIO | None = None

    def start(self, columns: list[str]) -> None:
        self._file = self._tmp.open("w", encoding="utf-8")
        self._file.write(",".join(columns) + "\n")

    def write(self, rows: np.ndarray) -> None:
        assert self._file is not None, "start() first"
        self._file.write(_csv_lines(rows))
        self._file.flush()  # the rows done are on disk even if the process dies later

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
            os.replace(self._tmp, self.path)


def clear_run_files(out_dir: Path, keep: tuple[str, ...] = ()) -> None:
    """Remove an earlier run's files from `out_dir` (:data:`RUN_FILES` and their temporary files), except
    `keep`: a run folder holds one run's files only, never a new metrics.json beside an old figure.png. Other
    files in the folder are not vsredund's and are left alone."""
    for name in RUN_FILES:
        if name not in keep:
            (out_dir / name).unlink(missing_ok=True)
        (out_dir / f"{name}.tmp").unlink(missing_ok=True)


def write_metrics(out_dir: Path, metrics: dict[str, Any]) -> Path:
    json_path = out_dir / METRICS_FILE
    _atomic_write(json_path, json.dumps(metrics, indent=2, sort_keys=True, default=_json_default) + "\n")
    return json_path


def write_run(out_dir: Path | str, traj: Trajectory, metrics: dict[str, Any]) -> list[Path]:
    """trajectory.csv and metrics.json in `out_dir` (created), an earlier run's figure.png removed; the paths
    written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    clear_run_files(out_dir, keep=(TRAJECTORY_FILE, METRICS_FILE))
    csv_path = out_dir / TRAJECTORY_FILE
    _atomic_write(csv_path, trajectory_csv(traj))
    return [csv_path, write_metrics(out_dir, metrics)]


def _json_default(value: object) -> object:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def read_trajectory_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """The columns and data of a trajectory.csv (for tests and comparisons)."""
    with path.open(encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        has_rows = bool(f.readline().strip())
    if not has_rows:  # a run stopped before its first row
        return header, np.zeros((0, len(header)))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, data
