"""A servo run as a table: one row per iteration, named columns, plus the run's outcome.

Rows are written into a preallocated array (no per-iteration allocation or I/O) by
:class:`TrajectoryRecorder`, which maps an iteration record's fields to columns by name; ``Trajectory`` is
what metrics, files, plots and Rerun read.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from vsredund.plant import JointInfo

if TYPE_CHECKING:
    from vsredund.servo import Iteration

__all__ = ["TWIST", "Trajectory", "TrajectoryRecorder", "column_names"]

TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")


def column_names(n_features: int, n_joints: int | None) -> list[str]:
    """CSV column order. Twists are camera-frame (m/s, rad/s); e_i = s_i − s*_i; s_i normalised coordinates."""
    names = [
        *_SCALARS,
        *TWIST,
        *(f"main_{c}" for c in TWIST),
        *(f"sec_{c}" for c in TWIST),
        *(f"e{i}" for i in range(n_features)),
        *(f"s{i}" for i in range(n_features)),
    ]
    if n_joints is not None:
        names += [f"q_{i + 1}" for i in range(n_joints)]
        names += [f"qdot_{i + 1}" for i in range(n_joints)]
    return names


@dataclass
class Trajectory:
    columns: list[str]
    data: NDArray[np.float64]  # rows × columns
    dt_s: float
    s_star: NDArray[np.float64]
    has_secondary: bool
    converged: bool = False
    stop_reason: str | None = None  # why the run stopped early (None: converged or ran out of iterations)
    events: list[str] = field(default_factory=list)
    joints: JointInfo | None = None  # names and limits of an arm's joints; None for the free camera
    band_rho: float | None = None  # joint-limit activation band (fraction of the range) when a task uses one
    extra_metrics: Mapping[str, float | int] = field(default_factory=dict)  # plant / build facts for metrics.json

    def __len__(self) -> int:
        return int(self.data.shape[0])

    def column(self, name: str) -> NDArray[np.float64]:
        return self.data[:, self.columns.index(name)]

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """``trajectory["error_norm"]``: one column by name (a view)."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r} (columns: {', '.join(self.columns)})")
        return self.column(name)

    def to_pandas(self) -> Any:
        """A pandas DataFrame of the rows, indexed by iteration (pandas is an optional dependency)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Trajectory.to_pandas() needs pandas: pip install pandas") from None
        frame = pd.DataFrame(self.data, columns=self.columns)
        frame["iteration"] = frame["iteration"].astype(int)
        return frame.set_index("iteration")

    def block(self, prefix: str, count: int, start: int = 0) -> NDArray[np.float64]:
        """Columns prefix{start}…prefix{start+count−1} as a rows × count array."""
        i = self.columns.index(f"{prefix}{start}")
        return self.data[:, i : i + count]

    def twist(self, prefix: str = "") -> NDArray[np.float64]:
        i = self.columns.index(f"{prefix}vx")
        return self.data[:, i : i + 6]


class TrajectoryRecorder:
    """Preallocated row store: :meth:`record` writes one iteration's row, each field to its named column."""

    def __init__(self, n_features: int, joints: JointInfo | None, capacity: int) -> None:
        self.columns = column_names(n_features, None if joints is None else len(joints.names))
        index = {name: i for i, name in enumerate(self.columns)}
        self._data = np.zeros((capacity, len(self.columns)))
        self._count = 0
        self._n_features = n_features
        self._has_joints = joints is not None
        self._n_joints = 0 if joints is None else len(joints.names)
        # Column indices resolved once, by name: the per-iteration writes use integers only.
        self._c_scalars = np.array([index[name] for name in _SCALARS])
        self._c_twist, self._c_main, self._c_sec = index["vx"], index["main_vx"], index["sec_vx"]
        self._c_e, self._c_s = index["e0"], index["s0"]
        self._c_q = index.get("q_1", 0)
        self._c_qdot = index.get("qdot_1", 0)

    def record(self, it: Iteration) -> NDArray[np.float64]:
        """Write iteration `it` into the next row and return that row (a view)."""
        row = self._data[self._count]
        self._count += 1
        step = it.step
        # saturation_scale: 1 when converged (nothing applied, nothing saturated), the plant's factor when
        # applied, 0 on a stop (nothing applied)
        scale = it.applied.scale if it.applied is not None else (0.0 if it.twists is None else 1.0)
        row[self._c_scalars] = (  # in the order of _SCALARS
            it.k,
            it.time_s,
            step.error_norm,
            step.switch_weight,
            step.law_weight,
            step.projector_weight,
            step.gain,
            float(step.degenerate),
            _secondary_ratio(step.qdot_secondary, step.g),
            scale,
        )
        if it.twists is not None:
            total, main, secondary = it.twists
            row[self._c_twist : self._c_twist + 6] = total
            row[self._c_main : self._c_main + 6] = main
            row[self._c_sec : self._c_sec + 6] = secondary
        k = self._n_features
        row[self._c_e : self._c_e + k] = it.error
        row[self._c_s : self._c_s + k] = it.measurement.s
        q = it.measurement.q
        if self._has_joints and q is not None:
            row[self._c_q : self._c_q + self._n_joints] = q
        if self._has_joints and it.applied is not None:
            row[self._c_qdot : self._c_qdot + self._n_joints] = it.applied.qdot
        return row

    def finish(self) -> NDArray[np.float64]:
        return self._data[: self._count].copy()


_SCALARS = (
    "iteration",
    "time",
    "error_norm",
    "switch_weight",
    "law_weight",
    "projector_weight",
    "gain",
    "fallback",
    "secondary_ratio",
    "saturation_scale",
)


def _secondary_ratio(qdot_secondary: NDArray[np.float64], g: NDArray[np.float64] | None) -> float:
    """‖P g‖ / ‖g‖: how much of the secondary motion survives the projector (0 without g)."""
    if g is None:
        return 0.0
    g_norm = float(np.linalg.norm(g))
    return float(np.linalg.norm(qdot_secondary)) / g_norm if g_norm > 0.0 else 0.0
