"""A sweep spec (TOML) → a validated plan: one :class:`PlannedRun` per (grid cell, draw), every variant
checked through :meth:`Scenario.with_` before any run starts.

    base = "paper-case2b"        # a bundled scenario name, or a path (relative to this file)
    seed = 7                     # required with [random]
    runs = 200                   # random draws, the same draws under every grid cell (paired)
    [set]                        # optional: fixed overrides of the base, dotted scenario keys
    max_iterations = 600
    [grid]                       # optional: every combination, in file order; a value may be a table
    "controller.projector" = ["classic", "switched"]
    [random]                     # optional: drawn per draw index from the seed (see vsredund.sweep.sampling)
    "camera.start" = { around = "base", translation_m = 0.05, rotation_deg = 10 }
    "controller.gain" = { uniform = [0.3, 0.8] }
    "controller.e1" = { choice = [0.2, 0.3] }

A run is identified by ``run_id``: the first 16 hex digits of the sha256 of the canonical JSON of its
resolved config (``Scenario.to_mapping()``), so identical configs share one run whatever produced them.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeGuard

from vsredund.config import Scenario, load_scenario, resolve_scenario
from vsredund.errors import ScenarioError, VsredundError
from vsredund.sweep.sampling import Choice, Distribution, PoseBall, Uniform, key_generator

__all__ = ["PlannedRun", "SpecError", "SweepSpec", "grid_columns", "load_spec", "parse_spec", "plan_runs", "run_id_of"]

_TOP_KEYS = ("base", "seed", "runs", "description", "set", "grid", "random")
_POSE_BALL_KEYS = ("around", "translation_m", "rotation_deg")


class SpecError(VsredundError, ValueError):
    """A sweep spec is refused: the message names the spec file and the key."""


@dataclass(frozen=True)
class SweepSpec:
    path: Path
    base_ref: str  # as written in the spec
    base: Scenario  # with [set] applied
    seed: int
    runs: int
    fixed: dict[str, Any]
    grid: dict[str, list[Any]]
    random: dict[str, Distribution]
    description: str = ""

    def cells(self) -> list[dict[str, Any]]:
        """Every combination of the grid's values, in file order (one empty cell without a grid)."""
        keys = list(self.grid)
        return [dict(zip(keys, values, strict=True)) for values in itertools.product(*self.grid.values())]


@dataclass(frozen=True)
class PlannedRun:
    run_id: str
    cell: int
    draw: int
    params: dict[str, Any]  # one column per grid/random parameter (dotted names), resolved values
    scenario: Scenario


def run_id_of(scenario: Scenario) -> str:
    return _digest(_canonical(scenario.to_mapping()))


def _canonical(value: Any) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _digest(canonical: str) -> str:
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()[:16]


def load_spec(path: Path | str) -> SweepSpec:
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SpecError(f"{path}: cannot read sweep spec ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML ({exc})") from None
    return parse_spec(raw, path)


def parse_spec(raw: Mapping[str, Any], path: Path) -> SweepSpec:
    fail = _failer(path)
    unknown = [k for k in raw if k not in _TOP_KEYS]
    if unknown:
        raise fail(f"unknown key {unknown[0]!r} (known keys: {', '.join(_TOP_KEYS)})")
    if "base" not in raw or not isinstance(raw["base"], str):
        raise fail("base is required: a bundled scenario name or a path to a scenario file")
    base_ref = raw["base"]
    base = _load_base(base_ref, path, fail)
    tables = {}
    for name in ("set", "grid", "random"):
        table = raw.get(name, {})
        if not isinstance(table, dict):
            raise fail(f"[{name}] must be a table of dotted scenario keys, got {table!r}")
        tables[name] = table
    random_spec = tables["random"]
    seed = raw.get("seed")
    if seed is None and random_spec:
        raise fail("seed is required with [random] (an integer >= 0): the draws must be reproducible")
    seed = 0 if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail(f"seed must be an integer >= 0, got {seed!r}")
    runs = raw.get("runs", 1)
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise fail(f"runs must be an integer >= 1 (draws per grid cell), got {runs!r}")
    if runs > 1 and not random_spec:
        raise fail(f"runs = {runs} without [random] would repeat identical configs: give [random] or runs = 1")
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise fail(f"description must be a string, got {description!r}")
    for a, b in (("set", "grid"), ("set", "random"), ("grid", "random")):
        both = sorted(set(tables[a]) & set(tables[b]))
        if both:
            raise fail(f"{both[0]!r} is in both [{a}] and [{b}]: give each key in one table")

    fixed = dict(tables["set"])
    try:
        base = base.with_(fixed)
    except ScenarioError as exc:
        raise fail(f"[set]: {exc}") from None
    grid: dict[str, list[Any]] = {}
    for key, values in tables["grid"].items():
        if not isinstance(values, list) or not values:
            raise fail(f"[grid] {key!r} must be a non-empty list of values, got {values!r}")
        for value in values:  # each value alone first, so the message points at it
            try:
                base.with_({key: value})
            except ScenarioError as exc:
                raise fail(f"[grid] {key!r} = {value!r}: {exc}") from None
        grid[key] = values
    base_mapping = base.to_mapping()
    random: dict[str, Distribution] = {}
    for key, table in random_spec.items():
        random[key] = _distribution(key, table, _lookup(base_mapping, key), fail)
    return SweepSpec(path, base_ref, base, seed, runs, fixed, grid, random, description)


def plan_runs(spec: SweepSpec) -> list[PlannedRun]:
    """Every (cell, draw) as a validated scenario; a refused combination is a SpecError naming the cell."""
    fail = _failer(spec.path)
    base_mapping = spec.base.to_mapping()
    drawn: dict[str, list[tuple[Any, dict[str, Any]]]] = {
        key: dist.draw(key_generator(spec.seed, key), spec.runs, _lookup(base_mapping, key))
        for key, dist in spec.random.items()
    }
    # the canonical JSON of a config is {"key":value,...} with sorted keys: the base's tables are serialised
    # once, and each variant serialises only the tables it changes (the same bytes as _canonical of the whole)
    base_items = {key: f"{_canonical(key)}:{_canonical(value)}" for key, value in base_mapping.items()}
    planned = []
    for cell_index, cell in enumerate(spec.cells()):
        for draw in range(spec.runs):
            overrides = {**cell, **{key: values[draw][0] for key, values in drawn.items()}}
            try:
                scenario = spec.base.with_(overrides)
            except ScenarioError as exc:
                where = ", ".join(f"{k} = {v!r}" for k, v in overrides.items())
                raise fail(f"the variant ({where}) is refused: {exc}") from None
            # with_ keeps the tables it was not given as they are: only the overridden ones are read again
            changed = scenario.to_mapping({key.partition(".")[0] for key in overrides})
            resolved = {**base_mapping, **changed}
            items = {**base_items, **{key: f"{_canonical(key)}:{_canonical(value)}" for key, value in changed.items()}}
            run_id = _digest("{" + ",".join(items[key] for key in sorted(items)) + "}")
            params: dict[str, Any] = {}
            for key, value in cell.items():
                for column in _columns(key, value):
                    params[column] = _lookup(resolved, column)
            for key, values in drawn.items():
                params[key] = _lookup(resolved, key)
                params.update({f"{key}.{name}": extra for name, extra in values[draw][1].items()})
            planned.append(PlannedRun(run_id, cell_index, draw, params, scenario))
    return planned


def grid_columns(spec: SweepSpec, plan: Sequence[PlannedRun]) -> list[str]:
    """The parameter columns that come from the grid, in first-seen order (a table-valued grid entry gives
    one column per sub-key it sets)."""
    columns: dict[str, None] = {}
    for run in plan:
        columns.update(dict.fromkeys(c for c in run.params if any(c == k or c.startswith(k + ".") for k in spec.grid)))
    return list(columns)


def _failer(path: Path) -> Callable[[str], SpecError]:
    """Errors of one spec file start with its path."""
    return lambda message: SpecError(f"{path}: {message}")


def _load_base(ref: str, spec_path: Path, fail: Callable[[str], SpecError]) -> Scenario:
    candidate = Path(ref)
    if candidate.suffix == ".toml" and not candidate.is_absolute():
        candidate = spec_path.parent / candidate  # a path in a spec is relative to the spec
        ref = str(candidate)
    try:
        return load_scenario(resolve_scenario(ref))
    except ScenarioError as exc:
        raise fail(f"base = {ref!r}: {exc}") from None


def _columns(key: str, value: Any) -> list[str]:
    """A grid value given as a table ("controller" = [{projector = ...}]) becomes one column per sub-key."""
    if isinstance(value, dict):
        return [column for sub, v in value.items() for column in _columns(f"{key}.{sub}", v)]
    return [key]


def _lookup(mapping: Mapping[str, Any], dotted: str) -> Any:
    value: Any = mapping
    for part in dotted.split("."):
        value = value.get(part) if isinstance(value, Mapping) else None
    return value


def _number(value: Any) -> TypeGuard[float]:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _distribution(key: str, table: Any, base_value: Any, fail: Callable[[str], SpecError]) -> Distribution:
    where = f"[random] {key!r}"
    if not isinstance(table, dict):
        raise fail(f"{where} must be a table: {{ uniform = [a, b] }}, {{ choice = [...] }} or a pose ball")
    if "uniform" in table or "choice" in table:
        kind = "uniform" if "uniform" in table else "choice"
        extra = [k for k in table if k != kind]
        if extra:
            raise fail(f"{where}: unknown key {extra[0]!r} next to {kind} (give only {kind} = [...])")
        values = table[kind]
        if kind == "uniform":
            if not (isinstance(values, list) and len(values) == 2 and all(_number(v) for v in values)):
                raise fail(f"{where}: uniform must be [low, high], two finite numbers, got {values!r}")
            if not values[0] < values[1]:
                raise fail(f"{where}: uniform = [low, high] needs low < high, got {values!r}")
            return Uniform(float(values[0]), float(values[1]))
        if not isinstance(values, list) or not values:
            raise fail(f"{where}: choice must be a non-empty list of values, got {values!r}")
        return Choice(tuple(values))
    unknown = [k for k in table if k not in _POSE_BALL_KEYS]
    if unknown:
        raise fail(
            f"{where}: unknown key {unknown[0]!r} (a random key is {{ uniform = [a, b] }}, {{ choice = [...] }} "
            f"or a pose ball {{ {', '.join(_POSE_BALL_KEYS)} }})"
        )
    for name in ("translation_m", "rotation_deg"):
        value = table.get(name)
        if not (_number(value) and value >= 0):
            raise fail(f"{where}: {name} must be a number >= 0 (the ball's radius), got {value!r}")
    around = table.get("around", "base")
    if around == "base":
        if not (isinstance(base_value, list) and len(base_value) == 6):
            raise fail(f"{where}: around = 'base' needs a pose (6 numbers) in the base scenario, got {base_value!r}")
        center = None
    elif isinstance(around, list) and len(around) == 6 and all(_number(v) for v in around):
        center = tuple(float(v) for v in around)
    else:
        raise fail(f"{where}: around must be 'base' or a pose (t [m], θu [deg]: 6 numbers), got {around!r}")
    return PoseBall(center, float(table["translation_m"]), float(table["rotation_deg"]))
