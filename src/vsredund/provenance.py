"""Where a run's results come from, for metrics.json: the scenario source (file and content hash), the
resolved config, and the versions of vsredund and of the libraries that can shape a run.

Versions are read from the installed distributions' metadata (importlib.metadata), never by importing the
libraries: a free-camera run must not import mujoco, pinocchio or OpenCV just to name their versions.
``vsredund check`` never sees this: it computes metrics itself, and the golden files compare numbers only.
"""

from __future__ import annotations

import functools
import hashlib
from importlib import metadata
from pathlib import Path
from typing import Any

from vsredund.config import Scenario, load_scenario

__all__ = ["LIBRARIES", "provenance", "versions"]

# (what metrics.json calls it, the distributions that provide it, first installed one wins)
LIBRARIES = (
    ("vsredund", ("vsredund",)),
    ("numpy", ("numpy",)),
    ("mujoco", ("mujoco",)),
    ("pin", ("pin",)),
    ("opencv", ("opencv-python", "opencv-python-headless", "opencv-contrib-python", "opencv-contrib-python-headless")),
)


@functools.cache  # parsing a distribution's METADATA costs ~1 ms; the installed versions do not change mid-process
def _version(distributions: tuple[str, ...]) -> str | None:
    for dist in distributions:
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    return None  # not installed


@functools.lru_cache(maxsize=64)
def _source(path: Path, mtime_ns: int, size: int) -> tuple[str, Scenario]:
    """sha256 of a scenario file's bytes and the scenario it holds, read once per version of the file (the
    modification time and size are in the key): a sweep's runs share one base file."""
    return hashlib.sha256(path.read_bytes()).hexdigest(), load_scenario(path)


def provenance(scenario: Scenario) -> dict[str, Any]:
    """{"source": {...}, "config": {...}, "versions": {...}} for `scenario` as it was run."""
    path: Path | None = scenario.path
    if path is None:
        source: dict[str, Any] = {"path": None, "built_in_code": True}
    else:
        resolved = Path(path).resolve()
        stat = resolved.stat()
        sha256, as_in_file = _source(resolved, stat.st_mtime_ns, stat.st_size)
        # a scenario varied in code (Scenario.with_) keeps its file's path, but the file no longer says it all
        source = {"path": str(resolved), "sha256": sha256, "modified_in_code": as_in_file != scenario}
    return {"source": source, "config": scenario.to_mapping(), "versions": versions()}


def versions() -> dict[str, str | None]:
    """The installed versions of vsredund and of the libraries that can shape a run (None: not installed)."""
    return {name: _version(dists) for name, dists in LIBRARIES}
