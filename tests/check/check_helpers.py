"""Shared by the check tests: a modified copy of a bundled scenario, a private golden folder, the JSON report."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

from vsredund.check import golden_dir
from vsredund.config import scenario_paths

BASE = "paper-case2b"  # free camera, 412 iterations, about 50 ms per run


def copy_scenario(tmp_path: Path, *replacements: tuple[str, str], stem: str = BASE) -> Path:
    """The bundled BASE scenario with textual replacements, written to tmp_path/<stem>.toml (by default the
    same stem and name as BASE: golden files are keyed by scenario name, so the copy is checked against BASE's)."""
    text = scenario_paths()[BASE].read_text(encoding="utf-8")
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / f"{stem}.toml"
    path.write_text(text, encoding="utf-8")
    return path


def golden_copy(tmp_path: Path, *names: str) -> Path:
    """tmp_path/golden with copies of the bundled golden files of `names`."""
    gdir = tmp_path / "golden"
    gdir.mkdir(exist_ok=True)
    for name in names:
        shutil.copy(golden_dir() / f"{name}.json", gdir / f"{name}.json")
    return gdir


def read_report(directory: Path) -> dict[str, Any]:
    return json.loads((directory / "check-report.json").read_text(encoding="utf-8"))
