"""Reading a Rerun recording back with rerun's own API, for the recording tests."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

from rerun.chunk import RrdReader


def read_rrd(rrd: Path, *, record_batches: bool = False) -> tuple[dict[str, list], set[str]]:
    """Temporal chunks (or their Arrow record batches) per entity path, and the paths with static data."""
    temporal: dict[str, list] = defaultdict(list)
    static: set[str] = set()
    for chunk in RrdReader(rrd).stream():
        if chunk.is_static:
            static.add(chunk.entity_path)
        else:
            temporal[chunk.entity_path].append(chunk.to_record_batch() if record_batches else chunk)
    return temporal, static
