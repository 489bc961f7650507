"""Where a run's results come from, for metrics.json: the scenario source (file and content hash), the
resolved config, and the versions of vsredund and of the libraries that can shape a run.

Versions are read from the installed distributions' metadata (importlib.metadata), never by importing the
libraries: a free-camera run must not import mujoco, pinocchio or OpenCV just to name their versions.
``vsredund check`` never sees this: it computes metrics itself, and the golden files compare numbers only.
"""

from __future__ import annotations

import hashlib
from importlib import metadata
from pathlib import Path
from typing import Any

from vsredund.config import Scenario, load_scenario

__all__ = ["LIBRARIES", "provenance"]

# (what metrics.json calls it, the distributions that provide it, first installed one wins)
LIBRARIES = (
    ("vsredund", ("vsredund",)),
    ("numpy", ("numpy",)),
    ("mujoco", ("mujoco",)),
    ("pin", ("pin",)),
    ("opencv", ("opencv-python", "opencv-python-headless", "opencv-contrib-python", "opencv-contrib-python-headless")),
)


def _version(distributions: tuple[str, ...]) -> str | None:
    for dist in distributions:
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            continue
    return None  # not installed


def provenance(scenario: Scenario) -> dict[str, Any]:
    """{"source": {...}, "config": {...}, "versions": {...}} for `scenario` as it was run."""
    path: Path | None = scenario.path
    if path is None:
        source: dict[str, Any] = {"path": None, "built_in_code": True}
    else:
        data = Path(path).read_bytes()
        source = {"path": str(Path(path).resolve()), "sha256": hashlib.sha256(data).hexdigest()}
        # a scenario varied in code (Scenario.with_) keeps its file's path, but the file no longer says it all
        source["modified_in_code"] = load_scenario(path) != scenario
    return {
        "source": source,
        "config": scenario.to_mapping(),
        "versions": {name: _version(dists) for name, dists in LIBRARIES},
    }
