"""A servo run as a table: one row per iteration, named columns, plus the run's outcome.

:class:`TrajectoryRecorder` writes rows into a preallocated chunk (no per-iteration allocation or I/O) and
maps an iteration record's fields to columns by name. A full chunk is either kept (the rows stay in memory,
for the Python API) or handed to a :class:`RowSink` (e.g. trajectory.csv on disk) and to a
:class:`vsredund.metrics.RowSummary`, then reused: memory stays flat in the number of iterations.
``Trajectory`` is what metrics, files, plots and Rerun read.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from numpy.typing import NDArray

from vsredund.plant import Applied, JointInfo, Measurement

if TYPE_CHECKING:
    from vsredund.control.controller import ControlStep


class RowReducer(Protocol):
    """What the recorder hands each full chunk to (:class:`vsredund.metrics.RowSummary` is one): declared
    here so that the row store does not import the metrics that read it."""

    def update(self, rows: NDArray[np.float64]) -> None: ...


class RecordedIteration(Protocol):
    """What the recorder reads of one iteration (:class:`vsredund.servo.Iteration` is one), declared here so
    that the row store does not import the loop that fills it."""

    @property
    def k(self) -> int: ...
    @property
    def time_s(self) -> float: ...
    @property
    def measurement(self) -> Measurement: ...
    @property
    def error(self) -> NDArray[np.float64]: ...
    @property
    def features(self) -> NDArray[np.float64]: ...
    @property
    def step(self) -> ControlStep: ...
    @property
    def twists(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None: ...
    @property
    def applied(self) -> Applied | None: ...


__all__ = [
    "CHUNK_ROWS",
    "CONTROL_SCALARS",
    "E_PREFIX",
    "OCCLUSION_MARGIN",
    "QDOT_PREFIX",
    "Q_PREFIX",
    "S_PREFIX",
    "TWIST",
    "RowSink",
    "Trajectory",
    "TrajectoryRecorder",
    "column_names",
    "count_indexed",
    "current_column",
    "indexed_columns",
]

CHUNK_ROWS = 1024  # rows per chunk: ~0.5 MB for an arm's 60-odd columns, one write per 40 s of servoing

TWIST = ("vx", "vy", "vz", "wx", "wy", "wz")
OCCLUSION_MARGIN = "occlusion_margin_px"
# the prefixes of the indexed columns (see indexed_columns)
E_PREFIX, S_PREFIX, Q_PREFIX, QDOT_PREFIX = "e", "s", "q", "qdot"


def indexed_columns(prefix: str, count: int) -> list[str]:
    """``prefix_1 … prefix_count``: the one naming rule of every indexed column (s, e, q, qdot), counted from 1
    as in the paper's s_i and q_i, and with an underscore, so that ``e_1`` cannot be read as the
    ``[controller] e0`` / ``e1`` thresholds."""
    return [f"{prefix}_{i}" for i in range(1, count + 1)]


def count_indexed(columns: Sequence[str], prefix: str) -> int:
    """How many columns ``prefix_1``, ``prefix_2``, … (consecutive, from 1) `columns` holds."""
    present = set(columns)
    n = 0
    while f"{prefix}_{n + 1}" in present:
        n += 1
    return n


# vsredund 0.1.0 wrote e0…, s0… (from 0) and two secondary columns under names too close to the metrics':
# its trajectory.csv files are read under today's names for one release
_LEGACY_INDEXED = re.compile(r"([es])([0-9]+)")
_RENAMED_COLUMNS = {"secondary_ratio": "pg_norm_ratio", "secondary_fraction": "pg_along_g"}


def current_column(name: str) -> str | None:
    """Today's name of a renamed column of vsredund 0.1.0's trajectory.csv (``e0`` → ``e_1``, ``s7`` →
    ``s_8``, ``secondary_ratio`` → ``pg_norm_ratio``, ``secondary_fraction`` → ``pg_along_g``), or None when
    `name` was not renamed. For reading old files, until the next release."""
    m = _LEGACY_INDEXED.fullmatch(name)
    return _RENAMED_COLUMNS.get(name) if m is None else f"{m[1]}_{int(m[2]) + 1}"


def column_names(n_features: int, n_joints: int | None, occluder: bool = False) -> list[str]:
    """CSV column order. Twists are camera-frame (m/s, rad/s); ``e_i`` = s_i − s*_i, ``s_i`` normalised
    coordinates (i = 1 … k); an arm's ``q_i`` [rad] and ``qdot_i`` [rad/s] (i = 1 … n); with an occluder,
    ``occlusion_margin_px``: its image's smallest margin to a feature (NaN while not in view). The secondary
    task's ``pg_norm_ratio``, ``pg_along_g`` and ``g_norm`` are defined in :mod:`vsredund.metrics`."""
    names = [
        *_SCALARS,
        *TWIST,
        *(f"main_{c}" for c in TWIST),
        *(f"sec_{c}" for c in TWIST),
        *indexed_columns(E_PREFIX, n_features),
        *indexed_columns(S_PREFIX, n_features),
    ]
    if n_joints is not None:
        names += indexed_columns(Q_PREFIX, n_joints)
        names += indexed_columns(QDOT_PREFIX, n_joints)
    if occluder:
        names.append(OCCLUSION_MARGIN)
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
    interrupted: bool = False  # stopped on request (SIGINT / SIGTERM): the rows are those done until then
    # A run streamed to a RowSink: `data` holds only the last row, `summary` the reductions the metrics need
    # and `streamed_rows` the number of rows written. None: every row is in `data`.
    summary: RowReducer | None = None
    streamed_rows: int | None = None
    # the main task's declaration (vsredund.vision.FeatureTask): one name per feature (the s_i / e_i columns
    # in order), and whether the features are image points (x1, y1, x2, y2, …), the only ones drawn as points
    feature_names: tuple[str, ...] = ()
    image_points: bool = False

    def __len__(self) -> int:
        return int(self.data.shape[0]) if self.streamed_rows is None else self.streamed_rows

    def column(self, name: str) -> NDArray[np.float64]:
        return self.data[:, self.columns.index(name)]

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """``trajectory["error_norm"]``: one column by name (a view)."""
        if name not in self.columns:
            raise KeyError(f"no column {name!r} (columns: {', '.join(self.columns)})")
        return self.column(name)

    def to_pandas(self) -> Any:
        """A pandas DataFrame of the rows, indexed by iteration (pandas is imported here: a run does not need it)."""
        import pandas as pd

        frame = pd.DataFrame(self.data, columns=self.columns)
        frame["iteration"] = frame["iteration"].astype(int)
        return frame.set_index("iteration")

    def block(self, prefix: str, count: int) -> NDArray[np.float64]:
        """Columns ``prefix_1 … prefix_count`` as a rows × count array (a view): ``block("s", 8)`` the
        features, ``block("q", 7)`` a Panda's joint positions."""
        i = self.columns.index(f"{prefix}_1")
        return self.data[:, i : i + count]

    def twist(self, prefix: str = "") -> NDArray[np.float64]:
        i = self.columns.index(f"{prefix}vx")
        return self.data[:, i : i + 6]


class RowSink(Protocol):
    """Where a streamed run's rows go, chunk by chunk, as they are produced (trajectory.csv on disk)."""

    def start(self, columns: list[str]) -> None: ...

    def write(self, rows: NDArray[np.float64]) -> None: ...


class TrajectoryRecorder:
    """Chunked row store: :meth:`record` writes one iteration's row, each field to its named column. Without
    a sink every chunk is kept; with one, a full chunk goes to the sink and the summary and is reused."""

    def __init__(
        self,
        n_features: int,
        joints: JointInfo | None,
        *,
        sink: RowSink | None = None,
        summary: RowReducer | None = None,
        chunk_rows: int = CHUNK_ROWS,
        occluder: bool = False,
    ) -> None:
        self.columns = column_names(n_features, None if joints is None else len(joints.names), occluder)
        index = {name: i for i, name in enumerate(self.columns)}
        self._sink, self._summary = sink, summary
        self._chunk = np.zeros((chunk_rows, len(self.columns)))
        self._kept: list[NDArray[np.float64]] = []
        self._count = 0  # rows in the current chunk
        self._flushed = 0  # rows handed to the sink
        self._last: NDArray[np.float64] | None = None  # the last row handed to the sink
        self._has_joints = joints is not None
        n_joints = 0 if joints is None else len(joints.names)
        # Column slices resolved once, by name: the per-iteration writes index with them only.
        # the scalars are the first columns, in the order of _SCALARS: one slice, no fancy indexing
        self._n_scalars = len(_SCALARS)

        def block(first: str, count: int) -> slice:
            start = index.get(first, 0)  # no q_1 / qdot_1 without joints: that empty slice is never written
            return slice(start, start + count)

        self._twist, self._main, self._sec = block("vx", 6), block("main_vx", 6), block("sec_vx", 6)
        self._e, self._s = block(f"{E_PREFIX}_1", n_features), block(f"{S_PREFIX}_1", n_features)
        self._q, self._qdot = block(f"{Q_PREFIX}_1", n_joints), block(f"{QDOT_PREFIX}_1", n_joints)
        self._c_occlusion = index.get(OCCLUSION_MARGIN)
        if sink is not None:
            sink.start(self.columns)

    @property
    def streamed(self) -> bool:
        return self._sink is not None

    @property
    def rows(self) -> int:
        """Rows recorded so far."""
        return self._flushed + sum(c.shape[0] for c in self._kept) + self._count

    def _flush(self) -> None:
        """Hand the current chunk on (sink and summary) or keep it, and start an empty one."""
        rows = self._chunk[: self._count]
        if self._sink is None:
            self._kept.append(rows.copy())
        else:
            self._sink.write(rows)
            if self._summary is not None:
                self._summary.update(rows)
            self._flushed += self._count
            if self._count:
                self._last = rows[-1].copy()
        self._count = 0

    def record(self, it: RecordedIteration) -> NDArray[np.float64]:
        """Write iteration `it` into the next row and return that row (a view)."""
        if self._count == self._chunk.shape[0]:
            self._flush()
        row = self._chunk[self._count]
        self._count += 1
        step = it.step
        # saturation_scale: 1 when converged (nothing applied, nothing saturated), the plant's factor when
        # applied, 0 on a stop (nothing applied)
        scale = it.applied.scale if it.applied is not None else (0.0 if it.twists is None else 1.0)
        row[: self._n_scalars] = (  # in the order of _SCALARS
            it.k,
            it.time_s,
            step.error_norm,
            step.switch_weight,
            step.law_weight,
            step.projector_weight,
            step.gain,
            float(step.degenerate),
            *_secondary_measures(step.qdot_secondary, step.g),  # pg_norm_ratio, pg_along_g, g_norm
            scale,
        )
        if it.twists is not None:
            row[self._twist], row[self._main], row[self._sec] = it.twists  # total, main, secondary
        row[self._e] = it.error
        row[self._s] = it.features
        q = it.measurement.q
        if self._has_joints and q is not None:
            row[self._q] = q
        if self._has_joints and it.applied is not None:
            row[self._qdot] = it.applied.qdot
        if self._c_occlusion is not None:
            occlusion = it.measurement.occlusion
            row[self._c_occlusion] = np.nan if occlusion is None else float(occlusion.margin_px.min())
        return row

    def finish(self) -> NDArray[np.float64]:
        """Every row (kept), or only the last one (streamed: the rest is in the sink)."""
        self._flush()
        if self._sink is None:
            return np.concatenate(self._kept) if len(self._kept) > 1 else self._kept[0]
        return np.zeros((0, len(self.columns))) if self._last is None else self._last[None, :]


# the scalars a control step logs, in column order (the compiled kernel returns them in this order too)
CONTROL_SCALARS = (
    "error_norm",
    "switch_weight",
    "law_weight",
    "projector_weight",
    "gain",
    "fallback",
    "pg_norm_ratio",
    "pg_along_g",
    "g_norm",
)
_SCALARS = ("iteration", "time", *CONTROL_SCALARS, "saturation_scale")


def _secondary_measures(
    qdot_secondary: NDArray[np.float64], g: NDArray[np.float64] | None
) -> tuple[float, float, float]:
    """(pg_norm_ratio, pg_along_g, g_norm) of one iteration (their definitions: the table of
    :mod:`vsredund.metrics`), from three dot products, all 0 without g or with g = 0; ‖g‖ equals
    np.linalg.norm(g) to the bit (both are the square root of the same dot product)."""
    if g is None:
        return 0.0, 0.0, 0.0
    g_norm2 = float(g.dot(g))  # ndarray.dot: the product of @, without matmul's dispatch on 6-vectors
    if g_norm2 == 0.0:
        return 0.0, 0.0, 0.0
    g_norm = math.sqrt(g_norm2)
    return math.sqrt(qdot_secondary.dot(qdot_secondary)) / g_norm, float(qdot_secondary.dot(g)) / g_norm2, g_norm
