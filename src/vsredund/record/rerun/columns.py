"""Rerun columns built straight from numpy: ready Arrow arrays, 4×4 transforms and growing polylines.

The observer sends its buffered rows with ``send_columns``; these helpers build the Arrow arrays with numpy
indexing, skipping Rerun's per-row Python conversions.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyarrow as pa
import rerun as rr
from numpy.typing import NDArray

from vsredund.record.rerun.paths import TRAJECTORY_BLOCK

__all__ = ["ArrowBatch", "Blocks", "arrow_types", "send_transforms"]


class ArrowBatch:
    """A ready Arrow array as a Rerun component batch (``ComponentBatchLike``), skipping Python conversions."""

    __slots__ = ("array",)

    def __init__(self, array: Any) -> None:
        self.array = array

    def as_arrow_array(self) -> Any:
        return self.array


def arrow_types() -> tuple[Any, Any, Any]:
    """The Arrow types Rerun uses for Mat3x3 and 2-D/3-D line strips (taken from its own conversions)."""
    mat = rr.components.TransformMat3x3Batch([np.eye(3)]).as_arrow_array().type
    strip2 = rr.components.LineStrip2DBatch([[[0.0, 0.0]]]).as_arrow_array().type
    strip3 = rr.components.LineStrip3DBatch([[[0.0, 0.0, 0.0]]]).as_arrow_array().type
    return mat, strip2, strip3


def send_transforms(
    rec: rr.RecordingStream, path: str, times: list[Any], T: NDArray[np.float64], mat_type: Any
) -> None:
    """Rows of Transform3D (translation + 3×3 matrix) from T (rows × 4×4), at `times`."""
    columns = rr.Transform3D.columns(translation=T[:, :3, 3])
    mats = np.ascontiguousarray(T[:, :3, :3].transpose(0, 2, 1), dtype=np.float32).ravel()  # column-major
    mat = pa.FixedSizeListArray.from_arrays(pa.array(mats), type=mat_type)
    rec.send_columns(path, times, [*columns, rr.ComponentColumn(rr.Transform3D.descriptor_mat3x3(), ArrowBatch(mat))])


class Blocks:
    """Growing polylines (one per point) split into blocks of TRAJECTORY_BLOCK iterations, one entity each.

    The row of iteration k in block k // B holds each line from the block's start (and the previous point,
    so that blocks join) up to k: the data per iteration is bounded, and scrubbing back in time shows
    exactly the path so far. Sent as columns, built with numpy indexing (no per-strip Python objects)."""

    def __init__(
        self,
        rec: rr.RecordingStream,
        base: str,
        capacity: int,
        n_lines: int,
        dim: int,
        style: Any,
        descriptor: Any,
        strip_type: Any,
    ) -> None:
        self.rec, self.base, self.n_lines, self.dim = rec, base, n_lines, dim
        self.style, self.descriptor, self.strip_type = style, descriptor, strip_type
        self.points = np.zeros((capacity, n_lines, dim), dtype=np.float32)
        self.paths: dict[int, str] = {}

    def put(self, ks: NDArray[np.int64], points: NDArray[np.float64]) -> None:
        """Store the points (rows × lines × dim) of iterations ks, growing the store past its capacity (a
        loop longer than the scenario's budget)."""
        needed = int(ks.max()) + 1
        if needed > len(self.points):
            grown = np.zeros((max(needed, 2 * len(self.points)), self.n_lines, self.dim), dtype=np.float32)
            grown[: len(self.points)] = self.points
            self.points = grown
        self.points[ks] = points

    def send(self, ks: NDArray[np.int64], times_s: NDArray[np.float64]) -> None:
        """Rows for iterations ks (consecutive, ascending) whose points are already stored (:meth:`put`)."""
        blocks = ks // TRAJECTORY_BLOCK
        n, flat = self.n_lines, self.points.reshape(-1, self.dim)
        strip_type = self.strip_type
        point_type = strip_type.value_type
        for block in np.unique(blocks):
            rows = np.flatnonzero(blocks == block)
            path = self.paths.get(int(block))
            if path is None:
                path = self.paths[int(block)] = f"{self.base}/{int(block):04d}"  # once per block
                self.rec.log(path, self.style, static=True)
            k = ks[rows]
            starts = np.maximum(int(block) * TRAJECTORY_BLOCK - 1, 0)
            lengths = np.repeat(k - starts + 1, n)  # (rows × lines)
            base = np.tile(starts * n + np.arange(n), len(k))
            offsets = np.zeros(len(lengths) + 1, dtype=np.int32)
            np.cumsum(lengths, out=offsets[1:])
            within = np.arange(offsets[-1]) - np.repeat(offsets[:-1], lengths)
            index = np.repeat(base, lengths) + n * within
            values = pa.FixedSizeListArray.from_arrays(pa.array(flat[index].ravel()), type=point_type)
            strips = pa.ListArray.from_arrays(pa.array(offsets), values, type=strip_type)
            times = [rr.TimeColumn("iteration", sequence=k), rr.TimeColumn("time", duration=times_s[rows])]
            column = rr.ComponentColumn(self.descriptor, ArrowBatch(strips), lengths=np.full(len(k), n))
            self.rec.send_columns(path, times, [column])
