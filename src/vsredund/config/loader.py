"""Scenario files (TOML) → :class:`Scenario`. The sections own their defaults and checks; the loader parses,
refuses unknown tables and tables that do not apply to the plant, and adds the file's name to every message."""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any

from vsredund.config.convert import did_you_mean
from vsredund.config.fields import ConfigError
from vsredund.config.plant import ARM_ONLY, FREE_CAMERA, looks_like_path
from vsredund.config.sections import Scenario
from vsredund.errors import ScenarioError
from vsredund.resources import bundled_scenario_paths, bundled_scenarios_dir

__all__ = [
    "TABLES",
    "load_scenario",
    "parse_scenario",
    "resolve_scenario",
    "scenario_paths",
    "scenarios_dir",
]

TABLES = (
    "target",
    "camera",
    "controller",
    "robot",
    "vision",
    "secondary",
    "joint_limits",
    "obstacle_avoidance",
    "occluder",
    "occlusion_avoidance",
)
_ARM_TABLES = ("robot", "vision")
ARRAY_TABLES = ("obstacles",)  # arrays of tables: [[obstacles]], one entry each


def parse_scenario(raw: dict[str, Any], source: str, path: Path | None = None) -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML document; `source` names it in error messages."""
    try:
        for table, value in raw.items():
            if isinstance(value, dict) and table in ARRAY_TABLES:
                raise ConfigError(f"[{table}] must be an array of tables: write [[{table}]], once per entry")
            if isinstance(value, dict) and table not in TABLES:
                raise ConfigError(f"unknown table [{table}]{_table_hint(table)} (known tables: {_KNOWN_TABLES})")
            is_array = isinstance(value, list) and value and all(isinstance(v, dict) for v in value)
            if is_array and table not in ARRAY_TABLES and table not in TABLES:
                hint = _table_hint(table)
                raise ConfigError(f"unknown array of tables [[{table}]]{hint} (known tables: {_KNOWN_TABLES})")
        plant = raw.get("plant")
        if plant == FREE_CAMERA:
            for table in _ARM_TABLES:  # even with default values: a table that is given must act
                if table in raw:
                    raise ConfigError(f"[{table}] {ARM_ONLY}")
        elif path is not None and isinstance(plant, str) and looks_like_path(plant):
            # a robot folder is relative to the scenario file, so a scenario and its robot move together
            # (absolute: a file opened as "case.toml" has the parent ".", and "./arm" must stay a path)
            raw = {**raw, "plant": str(path.parent.absolute() / Path(plant).expanduser())}
        scenario: Scenario = Scenario.from_mapping(raw, path=path)
    except ConfigError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    return scenario


_KNOWN_TABLES = ", ".join([*(f"[{t}]" for t in TABLES), *(f"[[{t}]]" for t in ARRAY_TABLES)])


def _table_hint(table: str) -> str:
    """ ", did you mean [secondary]?" for a misspelt table name, as the known tables are written."""
    written = {t: f"[{t}]" for t in TABLES} | {t: f"[[{t}]]" for t in ARRAY_TABLES}
    hint = did_you_mean(table, written, written.__getitem__)
    return f", {hint}" if hint else ""


def load_scenario(path: Path | str) -> Scenario:
    """Read and validate a scenario file; every problem is a ScenarioError naming the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read scenario file ({exc.strerror})") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{path}: not valid TOML ({exc})") from None
    return parse_scenario(raw, str(path), path)


def scenarios_dir() -> Path:
    """The bundled scenarios folder (package data, ``vsredund/data/scenarios``)."""
    return bundled_scenarios_dir()


def scenario_paths(directory: Path | None = None) -> dict[str, Path]:
    """{name: path} of the ``*.toml`` files in `directory`, by default the bundled scenarios."""
    if directory is None:
        return bundled_scenario_paths()
    return {p.stem: p for p in sorted(directory.glob("*.toml"))}


def resolve_scenario(name_or_path: str) -> Path:
    """A scenario file by its path, else a bundled scenario by its name. A scenario path is a file: a folder
    (e.g. a run's output folder called like the scenario it ran, ``--out paper-case2b``) never shadows a
    bundled name, and names a scenario nowhere."""
    candidate = Path(name_or_path)
    if candidate.is_file():
        return candidate
    known = scenario_paths()
    if name_or_path in known:
        return known[name_or_path]
    if candidate.is_dir():
        raise ScenarioError(f"{candidate}: is a folder, not a scenario file (a .toml file or a bundled name)")
    if candidate.suffix == ".toml" or any(sep and sep in name_or_path for sep in (os.sep, os.altsep)):
        raise ScenarioError(f"{candidate}: no such scenario file")
    hint = did_you_mean(name_or_path, known)
    hint = f" ({hint})" if hint else ""
    raise ScenarioError(f"unknown scenario {name_or_path!r}{hint}; `vsredund list` shows the {len(known)} bundled ones")
