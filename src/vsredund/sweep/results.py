"""A sweep's results on disk (pyarrow Parquet).

    DIR/parts/part-*.parquet   the outcomes, one row per finished run (OUTCOME_SCHEMA), a file per batch
                               of finished runs, each written to a temporary name and renamed into place, so
                               a killed sweep leaves only whole files: the run_ids there are done
    DIR/results.parquet        at the end: one row per (grid cell, draw) of the spec, its parameters, its
                               run's metrics expanded one column each under the names metrics.json uses
                               (lists and tables as JSON strings), status, stop_reason, error, wall time

The table's schema metadata (key ``vsredund.sweep``) holds the spec's description: the grid columns, the
random columns, the cells' labels; :func:`read_results` gives it back.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from vsredund.sweep.spec import PlannedRun, SpecError
from vsredund.sweep.worker import Outcome

__all__ = [
    "META_KEY",
    "OUTCOME_SCHEMA",
    "PARTS_DIR",
    "RESULTS_FILE",
    "PartWriter",
    "compact_parts",
    "read_outcomes",
    "read_results",
    "write_results",
]

PARTS_DIR = "parts"
RESULTS_FILE = "results.parquet"
META_KEY = b"vsredund.sweep"
OUTCOME_SCHEMA = pa.schema(
    [
        ("run_id", pa.string()),
        ("status", pa.string()),
        ("stop_reason", pa.string()),
        ("metrics_json", pa.string()),
        ("error", pa.string()),
        ("wall_time_s", pa.float64()),
        ("worker", pa.string()),
    ]
)


def _write_atomically(table: pa.Table, path: Path) -> None:
    tmp = path.with_name(path.name + ".tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)  # readers (and a resumed sweep) see the whole file or none of it


class PartWriter:
    """Buffers outcomes and writes a part file once `flush_rows` outcomes are waiting (but at most every
    `min_interval_s`: a compiled sweep finishes hundreds of runs a second, and each file costs milliseconds),
    and at least every `flush_s` seconds."""

    def __init__(self, out_dir: Path, flush_rows: int = 64, flush_s: float = 2.0, min_interval_s: float = 0.25) -> None:
        self.parts = out_dir / PARTS_DIR
        self.parts.mkdir(parents=True, exist_ok=True)
        self.flush_rows, self.flush_s, self.min_interval_s = flush_rows, flush_s, min_interval_s
        self._buffer: list[Outcome] = []
        self._last = time.monotonic()
        self._count = 0

    def add(self, outcomes: Iterable[Outcome]) -> None:
        self._buffer.extend(outcomes)
        elapsed = time.monotonic() - self._last
        if (len(self._buffer) >= self.flush_rows and elapsed >= self.min_interval_s) or elapsed >= self.flush_s:
            self.flush()

    def flush(self) -> None:
        if self._buffer:
            name = f"part-{time.time_ns():020d}-{os.getpid()}-{self._count:05d}.parquet"
            _write_atomically(pa.Table.from_pylist(self._buffer, schema=OUTCOME_SCHEMA), self.parts / name)
            self._count += 1
            self._buffer = []
        self._last = time.monotonic()


def read_outcomes(out_dir: Path) -> dict[str, Outcome]:
    """The finished runs in DIR/parts by run_id (the first record wins if a run appears twice)."""
    outcomes: dict[str, Outcome] = {}
    for path in sorted((out_dir / PARTS_DIR).glob("part-*.parquet")):
        for row in pq.read_table(path, schema=OUTCOME_SCHEMA).to_pylist():
            outcomes.setdefault(row["run_id"], row)
    return outcomes


def compact_parts(out_dir: Path, outcomes: Sequence[Outcome]) -> None:
    """Replace the part files by one holding `outcomes`, which must be what :func:`read_outcomes` gives of
    them (the sweep keeps it in memory rather than reading every part again). Written before the others are
    removed: a crash in between leaves duplicates, which :func:`read_outcomes` ignores."""
    parts = sorted((out_dir / PARTS_DIR).glob("part-*.parquet"))
    if len(parts) <= 1:
        return
    _write_atomically(
        pa.Table.from_pylist(outcomes, schema=OUTCOME_SCHEMA), out_dir / PARTS_DIR / "part-0-compacted.parquet"
    )
    for path in parts:
        if path.name != "part-0-compacted.parquet":
            path.unlink()


def _plain_metric(value: Any) -> Any:
    return json.dumps(value) if isinstance(value, list | dict) else value


def write_results(
    out_dir: Path, plan: Sequence[PlannedRun], outcomes: dict[str, Outcome], meta: dict[str, Any]
) -> Path:
    """DIR/results.parquet: a row per planned (cell, draw), joined with its run's outcome; `meta` (the table's
    metadata) holds the cells' labels, ``meta["cells"][cell]``."""
    labels: list[str] = meta["cells"]
    rows = []
    for run in plan:
        outcome = outcomes[run.run_id]
        metrics = json.loads(outcome["metrics_json"]) if outcome["metrics_json"] is not None else {}
        row: dict[str, Any] = {"run_id": run.run_id, "cell": run.cell, "cell_label": labels[run.cell]}
        row["draw"] = run.draw
        row.update(run.params)
        row.update(status=outcome["status"], stop_reason=outcome["stop_reason"], error=outcome["error"])
        row.update({name: _plain_metric(v) for name, v in metrics.items() if name != "stop_reason"})
        row.update(wall_time_s=outcome["wall_time_s"], worker=outcome["worker"])
        rows.append(row)
    columns: dict[str, None] = {}  # every column any row has, in first-seen order; absent = null
    for row in rows:
        columns.update(dict.fromkeys(row))
    table = pa.Table.from_pylist([{c: row.get(c) for c in columns} for row in rows])
    for name in ("stop_reason", "error", "worker"):  # all null in a sweep without any: still strings
        index = table.schema.get_field_index(name)
        if table.schema.field(index).type == pa.null():
            table = table.set_column(index, name, table.column(index).cast(pa.string()))
    table = table.replace_schema_metadata({META_KEY: json.dumps(meta).encode("utf-8")})
    path = out_dir / RESULTS_FILE
    _write_atomically(table, path)
    return path


def read_results(path: Path) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """(rows, the sweep's description) of a results.parquet, or of DIR/results.parquet given DIR."""
    if path.is_dir():
        path = path / RESULTS_FILE
    if not path.is_file():
        raise SpecError(f"{path}: no such file (a sweep's --out directory holds {RESULTS_FILE})")
    table = pq.read_table(path)
    raw = (table.schema.metadata or {}).get(META_KEY)
    if raw is None:
        raise SpecError(f"{path}: not a vsredund sweep result (no {META_KEY.decode()} metadata)")
    return table.to_pylist(), json.loads(raw)
