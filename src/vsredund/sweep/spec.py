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

A spec is named like a scenario: ``vsredund sweep case2-start-ball`` is a bundled spec
(``vsredund/data/sweeps/``), anything ending in ``.toml`` or holding a ``/`` is a path (:func:`resolve_spec`).

Each grid cell is labelled by the values the grid gives it (``projector=switched, gain_schedule=beta``), never
by a drawn value: a random key inside a grid's table (grid ``"controller"``, random ``"controller.gain"``) is
a column of its own, not part of the cell.

A run is identified by ``run_id``: the first 16 hex digits of the sha256 of the canonical JSON of its
resolved config (``Scenario.to_mapping()``), so identical configs share one run whatever produced them.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import tomllib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeGuard

from vsredund.config import Scenario, load_scenario, resolve_scenario
from vsredund.config.convert import did_you_mean
from vsredund.errors import ScenarioError, VsredundError
from vsredund.resources import bundled_sweep_paths
from vsredund.sweep.sampling import Choice, Distribution, PoseBall, Uniform, key_generator

__all__ = ["PlannedRun", "SpecError", "SweepSpec", "load_spec", "parse_spec", "plan_runs", "resolve_spec", "run_id_of"]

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

    def grid_columns(self) -> list[str]:
        """The dotted keys the grid sets, in file order: a table-valued entry gives one per sub-key any of its
        values sets (every cell has each column, with its resolved value where its own table leaves it out)."""
        columns = (column for key, values in self.grid.items() for value in values for column, _ in _leaves(key, value))
        return list(dict.fromkeys(columns))

    def cell_labels(self) -> list[str]:
        """Per cell, what its grid values set: ``projector=switched, gain_schedule=beta`` (each key by its last
        part, or in full where two grid columns share one); ``all`` without a grid."""
        columns = self.grid_columns()
        last = [column.rsplit(".", 1)[-1] for column in columns]
        short = {c: name if last.count(name) == 1 else c for c, name in zip(columns, last, strict=True)}
        labels = []
        for cell in self.cells():
            parts = [f"{short[column]}={value}" for key, v in cell.items() for column, value in _leaves(key, v)]
            labels.append(", ".join(parts) or "all")
        return labels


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


def resolve_spec(name_or_path: Path | str) -> Path:
    """A bundled sweep's name or a path to a spec file. A name ending in ``.toml`` or holding a path separator
    is a path and must be a file; any other is a bundled name first (a folder or file of that name in the
    working directory never shadows it), then a file of that name."""
    text = str(name_or_path)
    candidate = Path(text)
    if candidate.suffix == ".toml" or os.sep in text or "/" in text:
        if not candidate.is_file():
            raise SpecError(f"{candidate}: no such sweep spec file")
        return candidate
    known = bundled_sweep_paths()
    if text in known:
        return known[text]
    if candidate.is_file():
        return candidate
    hint = did_you_mean(text, known)
    hint = f" ({hint})" if hint else ""
    raise SpecError(
        f"unknown sweep {text!r}{hint}: give a bundled sweep ({', '.join(known)}; `vsredund list` shows them) "
        "or a path to a .toml spec"
    )


def load_spec(spec: Path | str, runs: int | None = None) -> SweepSpec:
    """Read and validate a spec, named or by path (:func:`resolve_spec`); `runs` replaces the spec's
    ``runs`` (the command's ``--runs``: the first draws of the same sweep, see vsredund.sweep.sampling)."""
    path = resolve_spec(spec)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise SpecError(f"{path}: cannot read sweep spec ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise SpecError(f"{path}: not valid TOML ({exc})") from None
    return parse_spec(raw, path, runs)


def parse_spec(raw: Mapping[str, Any], path: Path, runs: int | None = None) -> SweepSpec:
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
        if name in ("grid", "random") and name in raw and not table:  # it would silently run without it
            raise fail(f"[{name}] is empty: give it at least one dotted scenario key, or leave [{name}] out")
        tables[name] = table
    random_spec = tables["random"]
    seed = raw.get("seed")
    if seed is None and random_spec:
        raise fail("seed is required with [random] (an integer >= 0): the draws must be reproducible")
    seed = 0 if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise fail(f"seed must be an integer >= 0, got {seed!r}")
    if runs is not None and (isinstance(runs, bool) or not isinstance(runs, int) or runs < 1):  # the command's
        raise SpecError(f"--runs must be an integer >= 1 (draws per grid cell), got {runs!r}")
    given_runs = f"runs = {raw.get('runs', 1)}" if runs is None else f"--runs {runs}"
    runs = raw.get("runs", 1) if runs is None else runs
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise fail(f"runs must be an integer >= 1 (draws per grid cell), got {runs!r}")
    if runs > 1 and not random_spec:
        raise fail(f"{given_runs} without [random] would repeat identical configs: give [random] or runs = 1")
    description = raw.get("description", "")
    if not isinstance(description, str):
        raise fail(f"description must be a string, got {description!r}")
    for key, values in tables["grid"].items():
        if not isinstance(values, list) or not values:
            raise fail(f"[grid] {key!r} must be a non-empty list of values, got {values!r}")
        empty = next((v for v in values if isinstance(v, dict) and not _leaves(key, v)), None)
        if empty is not None:
            raise fail(f"[grid] {key!r} = {empty!r} sets no key: give each table at least one key = value")
    # the scenario keys each table sets: a table value sets each of its keys
    given = {
        "set": [column for key, value in tables["set"].items() for column, _ in _leaves(key, value)],
        "grid": [column for key, values in tables["grid"].items() for v in values for column, _ in _leaves(key, v)],
        "random": list(random_spec),
    }
    _refuse_overlaps(given, fail)
    base_mapping = base.to_mapping()
    for name, columns in given.items():
        for column in dict.fromkeys(columns):
            _refuse_unknown_key(base_mapping, f"[{name}] {column!r}", column, fail)

    fixed = dict(tables["set"])
    try:
        base = base.with_(fixed)
    except ScenarioError as exc:
        raise fail(f"[set]: {exc}") from None
    grid: dict[str, list[Any]] = {}
    for key, values in tables["grid"].items():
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
    grid_columns = spec.grid_columns()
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
            params = {column: _lookup(resolved, column) for column in grid_columns}
            for key, values in drawn.items():
                params[key] = _lookup(resolved, key)
                params.update({f"{key}.{name}": extra for name, extra in values[draw][1].items()})
            planned.append(PlannedRun(run_id, cell_index, draw, params, scenario))
    return planned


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


def _leaves(key: str, value: Any) -> list[tuple[str, Any]]:
    """(dotted key, value) of every key a value sets: a table ("controller" = {projector = ...}) one per
    sub-key, anything else itself."""
    if isinstance(value, dict):
        return [leaf for sub, v in value.items() for leaf in _leaves(f"{key}.{sub}", v)]
    return [(key, value)]


def _refuse_overlaps(given: Mapping[str, Sequence[str]], fail: Callable[[str], SpecError]) -> None:
    """Each scenario key in one of [set], [grid], [random] (`given`: the dotted keys each sets, tables
    expanded to their keys): a key given twice would be overridden silently (a grid's table setting
    controller.gain next to a random controller.gain, say)."""
    for a, b in (("set", "grid"), ("set", "random"), ("grid", "random")):
        both = [key for key in given[a] if key in given[b]]
        if both:
            raise fail(f"{both[0]!r} is in both [{a}] and [{b}]: give each key in one table")


def _refuse_unknown_key(mapping: Mapping[str, Any], where: str, dotted: str, fail: Callable[[str], SpecError]) -> None:
    """A key that is not in the base's resolved config (`mapping`, which holds every key a scenario knows,
    unset ones as None) is refused as unknown, with the closest known key: ``camera.strat`` is named as such,
    not as a pose missing from the base. Below a value that is not a table, the scenario's check speaks."""
    value: Any = mapping
    walked: list[str] = []
    for part in dotted.split("."):
        if not isinstance(value, Mapping):
            return
        if part not in value:
            hint = did_you_mean(".".join([*walked, part]), [".".join([*walked, k]) for k in value], n=1)
            hint = f"{hint} " if hint else ""
            table = f"[{'.'.join(walked)}]" if walked else "the top level"
            raise fail(f"{where}: unknown key ({hint}{table} has {', '.join(value)})")
        walked.append(part)
        value = value[part]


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
