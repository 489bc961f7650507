"""trajectory.csv and metrics.json. Written atomically (temporary file, then rename) so that an
interrupted run never leaves a half-written file that looks complete."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from vsredund.trajectory import Trajectory

__all__ = ["read_trajectory_csv", "trajectory_csv", "write_run"]


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def trajectory_csv(traj: Trajectory) -> str:
    """One row per iteration; integers for `iteration`, full float64 precision (repr) elsewhere."""
    lines = [",".join(traj.columns)]
    for row in traj.data:
        lines.append(",".join([str(int(row[0])), *(repr(float(x)) for x in row[1:])]))
    return "\n".join(lines) + "\n"


def write_run(out_dir: Path | str, traj: Trajectory, metrics: dict[str, Any]) -> list[Path]:
    """trajectory.csv and metrics.json in `out_dir` (created); the paths written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "trajectory.csv"
    json_path = out_dir / "metrics.json"
    _atomic_write(csv_path, trajectory_csv(traj))
    _atomic_write(json_path, json.dumps(metrics, indent=2, sort_keys=True, default=_json_default) + "\n")
    return [csv_path, json_path]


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
