"""trajectory.csv and metrics.json, written and read back. Written atomically (temporary file, then rename)
so that an interrupted run never leaves a half-written file that looks complete.

trajectory.csv holds every float at full float64 precision (``repr``, which round-trips exactly), so a run
folder read back (:func:`read_run`) gives the very numbers the run produced. Beside the metrics, metrics.json
holds two keys that are not metrics: ``provenance`` (:mod:`vsredund.provenance`) and ``trajectory_info``, what
a :class:`~vsredund.trajectory.Trajectory` holds beyond its rows (:func:`trajectory_info`).
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from vsredund.errors import VsredundError
from vsredund.plant import JointInfo
from vsredund.trajectory import Trajectory, current_column

__all__ = [
    "FIGURE_FILE",
    "METRICS_FILE",
    "PROVENANCE_KEY",
    "RUN_FILES",
    "TRAJECTORY_FILE",
    "TRAJECTORY_INFO_KEY",
    "RunFolderError",
    "clear_run_files",
    "read_run",
    "read_trajectory_csv",
    "trajectory_csv",
    "trajectory_info",
    "write_run",
]

TRAJECTORY_FILE, METRICS_FILE, FIGURE_FILE = "trajectory.csv", "metrics.json", "figure.png"
RUN_FILES = (TRAJECTORY_FILE, METRICS_FILE, FIGURE_FILE)  # every file a run writes in its folder
PROVENANCE_KEY, TRAJECTORY_INFO_KEY = "provenance", "trajectory_info"  # metrics.json keys that are not metrics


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
    `keep`: a run folder holds one run's files only, never a new metrics.json beside an old figure.png. An
    earlier run is recognised by its metrics.json: in a folder without one, a trajectory.csv or figure.png is
    someone else's and stays (a run overwrites only the names it writes); other files always stay."""
    earlier_run = (out_dir / METRICS_FILE).is_file()
    for name in RUN_FILES:
        if earlier_run and name not in keep:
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


def trajectory_info(traj: Trajectory) -> dict[str, Any]:
    """What reopening `traj` needs beyond trajectory.csv and the metrics (metrics.json's ``trajectory_info``):
    control period, desired features, joints and their limits, and which metrics the plant and the build
    added (their values are the metrics')."""
    joints = traj.joints
    return {
        "dt_s": traj.dt_s,
        "s_star": traj.s_star,
        "feature_names": list(traj.feature_names),
        "image_points": traj.image_points,
        "has_secondary": traj.has_secondary,
        "interrupted": traj.interrupted,
        "band_rho": traj.band_rho,
        "joints": None
        if joints is None
        else {
            "names": list(joints.names),
            "q_min_rad": joints.q_min_rad,
            "q_max_rad": joints.q_max_rad,
            "qdot_max_rad_s": joints.qdot_max_rad_s,
        },
        "extra_metrics": sorted(traj.extra_metrics),
    }


class RunFolderError(VsredundError):
    """A folder given as a saved run is not one (or not one this version can read): the message says why."""


def read_run(out_dir: Path) -> tuple[dict[str, Any], dict[str, Any], Trajectory]:
    """(metrics, provenance, trajectory) of a run folder written by ``vsredund run NAME --out DIR`` or
    :meth:`vsredund.Result.write`: the metrics and the trajectory's outcome (converged, stop reason, events)
    from metrics.json, its rows from trajectory.csv."""
    json_path, csv_path = out_dir / METRICS_FILE, out_dir / TRAJECTORY_FILE
    for path in (json_path, csv_path):
        if not path.is_file():
            raise RunFolderError(
                f"{out_dir}: not a run folder, it has no {path.name} (`vsredund run NAME --out {out_dir}` writes one)"
            )
    try:
        metrics = json.loads(json_path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise RunFolderError(f"{json_path}: cannot read it as JSON ({exc})") from None
    if not isinstance(metrics, dict) or TRAJECTORY_INFO_KEY not in metrics:
        raise RunFolderError(
            f"{json_path}: no {TRAJECTORY_INFO_KEY!r} key (written by an earlier vsredund): run it again with "
            f"`vsredund run NAME --out {out_dir}`"
        )
    info, prov = metrics.pop(TRAJECTORY_INFO_KEY), metrics.pop(PROVENANCE_KEY, {})
    try:
        columns, data = read_trajectory_csv(csv_path)
    except ValueError as exc:
        raise RunFolderError(f"{csv_path}: not a trajectory table ({exc})") from None
    try:
        joints = info["joints"]
        traj = Trajectory(
            columns=columns,
            data=data,
            dt_s=info["dt_s"],
            s_star=np.array(info["s_star"], dtype=np.float64),
            feature_names=tuple(info["feature_names"]),
            image_points=info["image_points"],
            has_secondary=info["has_secondary"],
            converged=metrics["converged"],
            stop_reason=metrics["stop_reason"],
            events=list(metrics["events"]),
            joints=None
            if joints is None
            else JointInfo(
                tuple(joints["names"]),
                np.array(joints["q_min_rad"], dtype=np.float64),
                np.array(joints["q_max_rad"], dtype=np.float64),
                np.array(joints["qdot_max_rad_s"], dtype=np.float64),
            ),
            band_rho=info["band_rho"],
            extra_metrics={key: metrics[key] for key in info["extra_metrics"]},
            interrupted=info["interrupted"],
        )
    except (KeyError, TypeError, ValueError) as exc:  # a hand-edited or truncated file
        raise RunFolderError(f"{json_path}: not as vsredund writes it ({type(exc).__name__}: {exc})") from None
    return metrics, prov, traj


def _json_default(value: object) -> object:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def read_trajectory_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """The columns and data of a trajectory.csv, every number as the run produced it (written with repr). A
    file of vsredund 0.1.0 is read under today's column names, with a FutureWarning (until the next release)."""
    with path.open(encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        has_rows = bool(f.readline().strip())
    renamed = {old: new for old in header if (new := current_column(old)) is not None}
    if renamed:
        pairs = ", ".join(f"{old} → {new}" for old, new in list(renamed.items())[:3])
        more = f", … ({len(renamed)} columns)" if len(renamed) > 3 else ""
        warnings.warn(
            f"{path}: column names of vsredund 0.1.0 read under today's names ({pairs}{more}); re-run the "
            "scenario to rewrite the file: this reading goes in the next release",
            FutureWarning,
            stacklevel=2,
        )
        header = [renamed.get(c, c) for c in header]
    if not has_rows:  # a run stopped before its first row
        return header, np.zeros((0, len(header)))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return header, data
