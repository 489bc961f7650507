"""Regression check of convergence metrics: run scenarios, compare with reviewed expectations (golden files).

Logic only (no printing); ``vsredund check`` (:mod:`vsredund.commands.check`) is the CLI on top.

Golden files
------------
One JSON file per scenario, ``<golden dir>/<scenario name>.json`` (default dir ``tests/golden``), keyed by
the scenario's ``name`` (not its file path), so a scenario copied elsewhere still finds its expectations::

    {
      "scenario": "paper-case2b",        # must equal the file stem
      "plant": "free-camera",            # informational
      "kind": "deterministic",           # "deterministic" | "rendered": which default tolerances --update uses
      "quick": true,                     # optional: also run this scenario under `check --quick`
      "note": "...",                     # optional free text for reviewers (JSON has no comments)
      "metrics": {
        "converged": {"equals": true},
        "iterations": {"value": 412, "abs": 2},
        "final_error_norm": {"max": 0.0001},
        "max_speed": {"value": 0.515994, "rel": 0.001},
        "min_joint_margin": {"min": 0.05},
        "events": {"equals": []},
        "some_metric": {"ignore": true, "note": "why it is not compared"}
      }
    }

A metric's *spec* says what may move and how much; every condition present must hold:

``{"equals": X}``
    the measured value is exactly X (bools, strings, lists, null, counts).
``{"value": v, "abs": a, "rel": r}``
    ``|measured - v| <= max(a, r * |v|)`` (either of ``abs``/``rel`` may be omitted, missing means 0).
``{"min": lo}``, ``{"max": hi}``
    bounds, alone or together with ``value``.
``{"ignore": true}``
    not compared (shown as "ignored").
``"note"``
    free text, allowed in every spec.

A metric whose value is an object is flattened into dotted names, one spec each
(``"detection_error_px": {"mean": …, "max": …}`` is checked as ``detection_error_px.mean`` and
``detection_error_px.max``). A metric in the golden file that the run does not produce (e.g. joint
margins for a free camera) is *skipped*, not failed; a measured metric that the golden file does not
list is *new* (shown, not compared; ``--update`` adds it). A scenario without a golden file has *no
expectation* and fails unless ``--update``.

Default tolerances (used by ``--update`` for metrics not yet in the file) depend on the kind of run:
free-camera and kinematic arm runs are deterministic (bit-identical on re-run), so the tolerances only
absorb harmless floating-point changes (another BLAS, a reordered sum): counts move by at most 1–2
iterations, floats by 0.1 %. Rendered runs (a ``[vision] features = "rendered"`` table, or metrics such
as ``detection_error_px``) go through a rasteriser and a corner detector and get looser tolerances.
See :func:`default_spec` and ``tests/golden/README.md``.

``--update`` rewrites the golden files from the measured values: new metrics get the default spec,
``equals``/``value`` are replaced by the measured value, hand-set tolerances (``abs``, ``rel``, ``note``,
``ignore``, ``quick``) are kept; a ``min``/``max`` bound the new value violates is replaced (and a
warning says so), so that an updated file always passes and the change shows in the diff for review.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import time
import traceback
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from vsredund.errors import VsredundError
from vsredund.resources import package_dir, source_checkout
from vsredund.scenario import Scenario, load_scenario, resolve_scenario, scenario_paths

DETERMINISTIC, RENDERED = "deterministic", "rendered"
SPEC_KEYS = ("equals", "value", "abs", "rel", "min", "max", "ignore", "note")
RENDERED_METRIC_KEYS = ("detection_error_px",)  # a metric that only rendered runs produce

OK, REGRESSED, SKIPPED, IGNORED, NEW = "ok", "REGRESSED", "skipped", "ignored", "new"
PASS, FAIL, NO_EXPECTATION, ERROR = "pass", "regressed", "no expectation", "error"


class GoldenError(VsredundError):
    """A golden file is malformed: the message names the file, the metric and what is expected."""


def golden_dir() -> Path:
    """The project's tests/golden/ when vsredund is imported from its checkout (editable install or
    ``PYTHONPATH=src``); an installed wheel has no golden files, so the caller must name a folder."""
    checkout = source_checkout()
    if checkout is None or not (checkout / "tests" / "golden").is_dir():
        raise GoldenError(
            f"no golden files to compare with: vsredund is installed at {package_dir()}, not run from its "
            "checkout; pass --golden DIR (a checkout's tests/golden, or your own folder of <scenario name>.json)"
        )
    return checkout / "tests" / "golden"


# --- the kind of run and default tolerances ------------------------------------------------------------


def scenario_kind(scenario: Scenario, metrics: dict[str, Any] | None = None) -> str:
    """ "rendered" when features come from rendered images, else "deterministic" (free camera, kinematic arm)."""
    vision = scenario.tables.get("vision", {})
    if isinstance(vision, dict) and vision.get("features") == "rendered":
        return RENDERED
    if metrics is not None and any(k.split(".")[0] in RENDERED_METRIC_KEYS for k in metrics):
        return RENDERED
    return DETERMINISTIC


def _sig(x: float, digits: int) -> float:
    return float(f"{x:.{digits}g}")


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def default_spec(metric: str, value: Any, kind: str, *, converged: bool, tolerance: float) -> dict[str, Any]:
    """The spec `--update` writes for a metric the golden file does not have yet.

    Deterministic runs: counts ±2 iterations (``iterations``), ±1 (``secondary_active_iterations``),
    exact for other integers; ``secondary_share`` ±0.002; other floats ±0.1 % (at least 1e-9, so that
    round-off around zero passes); for a converged run the final and minimum ‖e‖ only need to stay below
    the scenario's tolerance. Rendered runs: iterations ±5 % (at least 10), other counts ±10 % (at least 5),
    ``secondary_share`` ±0.02, floats ±5 % (at least 1e-6), pixel errors (``*_px*``) an upper bound of twice
    the measured value (at least 0.1 px), joint margins a lower bound of half the measured one. Everything
    else (bools, strings, lists, null) must be equal.
    """
    rendered = kind == RENDERED
    if metric in ("final_error_norm", "min_error_norm") and converged:
        return {"max": tolerance}
    if not _is_number(value) or (isinstance(value, float) and not math.isfinite(value)):
        return {"equals": value}
    if isinstance(value, int):
        if metric == "iterations":
            allowed = max(10, round(0.05 * value)) if rendered else 2
        elif metric == "fallback_iterations":
            allowed = max(2, round(0.1 * value)) if rendered else 0
        elif metric.endswith(("_iterations", "_count")):
            allowed = max(5, round(0.1 * value)) if rendered else 1
        else:
            allowed = max(2, round(0.1 * value)) if rendered else 0
        return {"value": value, "abs": allowed}
    v = _sig(float(value), 6)
    if metric == "secondary_share":
        return {"value": v, "abs": 0.02 if rendered else 0.002}
    if "_px" in metric and rendered:
        return {"max": _sig(max(0.1, 2.0 * abs(value)), 2)}
    if "margin" in metric and rendered and value > 0:
        return {"min": _sig(0.5 * value, 2)}
    rel, floor = (0.05, 1e-6) if rendered else (1e-3, 1e-9)
    if rel * abs(v) < floor:
        return {"value": v, "abs": floor}
    return {"value": v, "rel": rel}


# --- golden files: load, validate, compare, update, write ----------------------------------------------


def _validate_spec(source: str, metric: str, spec: Any) -> None:
    where = f"{source}: metric {metric!r}"
    if not isinstance(spec, dict):
        raise GoldenError(f'{where} must be an object like {{"value": 1.0, "abs": 0.1}}, got {spec!r}')
    unknown = [k for k in spec if k not in SPEC_KEYS]
    if unknown:
        raise GoldenError(f"{where}: unknown key(s) {', '.join(unknown)} (known: {', '.join(SPEC_KEYS)})")
    if not any(k in spec for k in ("equals", "value", "min", "max", "ignore")):
        raise GoldenError(f"{where} needs one of equals, value, min, max or ignore")
    if "equals" in spec and any(k in spec for k in ("value", "abs", "rel", "min", "max")):
        raise GoldenError(f"{where}: equals cannot be combined with value/abs/rel/min/max")
    if any(k in spec for k in ("abs", "rel")) and "value" not in spec:
        raise GoldenError(f"{where}: abs/rel need a value")
    for key in ("value", "min", "max", "abs", "rel"):
        if key in spec and not _is_number(spec[key]):
            raise GoldenError(f"{where}: {key} must be a number, got {spec[key]!r}")
    for key in ("abs", "rel"):
        if key in spec and not spec[key] >= 0:
            raise GoldenError(f"{where}: {key} must be >= 0, got {spec[key]!r}")
    if "ignore" in spec and spec["ignore"] is not True:
        raise GoldenError(f"{where}: ignore must be true (remove it to compare the metric)")


def load_golden(path: Path, name: str | None = None) -> dict[str, Any] | None:
    """The golden file at `path` (None when it does not exist), validated; GoldenError when malformed."""
    if not path.exists():
        return None
    try:
        golden = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise GoldenError(f"{path}: not a readable JSON file ({exc})") from None
    if not isinstance(golden, dict) or not isinstance(golden.get("metrics"), dict):
        raise GoldenError(f'{path}: expected an object with a "metrics" object')
    if name is not None and golden.get("scenario", name) != name:
        raise GoldenError(f'{path}: "scenario" is {golden.get("scenario")!r}, expected {name!r} (the file stem)')
    if "quick" in golden and not isinstance(golden["quick"], bool):
        raise GoldenError(f'{path}: "quick" must be true or false')
    for metric, spec in golden["metrics"].items():
        _validate_spec(str(path), metric, spec)
    return golden


def _fmt(x: Any) -> str:
    if isinstance(x, bool) or x is None:
        return json.dumps(x)
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, int):
        return str(x)
    text = json.dumps(x, ensure_ascii=False)
    return text if len(text) <= 60 else text[:57] + "..."


def expected_text(spec: dict[str, Any]) -> str:
    """A spec for humans: "412 ± 2", "0.47 ± 0.1%", "≤ 0.0001", "= true"."""
    if spec.get("ignore"):
        return "(ignored)"
    if "equals" in spec:
        return f"= {_fmt(spec['equals'])}"
    parts = []
    if "value" in spec:
        tol = []
        if spec.get("abs"):
            tol.append(f"± {_fmt(spec['abs'])}")
        if spec.get("rel"):
            tol.append(f"± {_fmt(spec['rel'] * 100)}%")
        parts.append(" ".join([_fmt(spec["value"]), " or ".join(tol) if tol else "exactly"]))
    if "min" in spec:
        parts.append(f"≥ {_fmt(spec['min'])}")
    if "max" in spec:
        parts.append(f"≤ {_fmt(spec['max'])}")
    return ", ".join(parts)


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return isinstance(a, bool) and isinstance(b, bool) and a == b
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_equal(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


@dataclass(frozen=True)
class MetricResult:
    metric: str
    expected: str  # human-readable spec ("" for new metrics)
    measured: str  # human-readable measured value ("" when absent)
    verdict: str  # ok, REGRESSED, skipped, ignored, new
    detail: str = ""  # what moved and by how much (regressions), why skipped
    spec: dict[str, Any] | None = None
    value: Any = None  # the measured value itself

    @property
    def regressed(self) -> bool:
        return self.verdict == REGRESSED

    def message(self) -> str:
        return f"{self.metric}: expected {self.expected}, measured {self.measured}: {self.detail}"


def compare_metric(metric: str, spec: dict[str, Any], measured: Any, present: bool = True) -> MetricResult:
    """One metric against its spec."""
    exp = expected_text(spec)
    if not present:
        return MetricResult(metric, exp, "", SKIPPED, "not produced by this run", spec)
    got = _fmt(measured)
    if spec.get("ignore"):
        return MetricResult(metric, exp, got, IGNORED, "", spec, measured)
    if "equals" in spec:
        if _equal(measured, spec["equals"]):
            return MetricResult(metric, exp, got, OK, "", spec, measured)
        return MetricResult(metric, exp, got, REGRESSED, f"was {_fmt(spec['equals'])}, now {got}", spec, measured)
    if not _is_number(measured):
        return MetricResult(metric, exp, got, REGRESSED, f"expected a number, got {got}", spec, measured)
    x = float(measured)
    problems = []
    if "value" in spec:
        v = float(spec["value"])
        allowed = max(float(spec.get("abs", 0.0)), float(spec.get("rel", 0.0)) * abs(v))
        if math.isnan(v) or math.isnan(x):
            if not (math.isnan(v) and math.isnan(x)):
                problems.append(f"was {_fmt(v)}, now {got}")
        elif abs(x - v) > allowed:
            problems.append(f"moved {x - v:+.3g}, allowed ± {allowed:.3g}")
    if "min" in spec and not x >= spec["min"]:
        problems.append(f"below min {_fmt(spec['min'])} by {spec['min'] - x:.3g}")
    if "max" in spec and not x <= spec["max"]:
        problems.append(f"above max {_fmt(spec['max'])} by {x - spec['max']:.3g}")
    if problems:
        return MetricResult(metric, exp, got, REGRESSED, "; ".join(problems), spec, measured)
    return MetricResult(metric, exp, got, OK, "", spec, measured)


def compare(golden: dict[str, Any], metrics: dict[str, Any]) -> list[MetricResult]:
    """Every metric of the golden file (in its order), then the measured ones it does not list (as "new")."""
    specs: dict[str, dict[str, Any]] = golden["metrics"]
    out = [compare_metric(m, spec, metrics.get(m), m in metrics) for m, spec in specs.items()]
    out += [
        MetricResult(m, "", _fmt(v), NEW, "not in the golden file", None, v)
        for m, v in metrics.items()
        if m not in specs
    ]
    return out


def updated_golden(
    old: dict[str, Any] | None,
    name: str,
    plant: str,
    kind: str,
    metrics: dict[str, Any],
    *,
    tolerance: float,
) -> tuple[dict[str, Any], list[str]]:
    """The golden file rewritten from `metrics`, keeping hand-set tolerances of `old`; plus warnings."""
    converged = bool(metrics.get("converged", False))
    warnings: list[str] = []
    old_specs: dict[str, dict[str, Any]] = dict(old["metrics"]) if old else {}
    specs: dict[str, dict[str, Any]] = {}
    for metric, value in metrics.items():
        fresh = default_spec(metric, value, kind, converged=converged, tolerance=tolerance)
        spec = dict(old_specs.pop(metric)) if metric in old_specs else None
        if spec is None:
            specs[metric] = fresh
            continue
        if spec.get("ignore"):
            pass
        elif "equals" in spec:
            spec["equals"] = value
        else:
            if not _is_number(value):
                warnings.append(f"{name}: {metric} is now {_fmt(value)}, not a number: spec replaced by the default")
                spec = {**fresh, **({"note": spec["note"]} if "note" in spec else {})}
            else:
                if "value" in spec:
                    spec["value"] = value if isinstance(value, int) else _sig(float(value), 6)
                for bound in ("min", "max"):
                    if bound not in spec or (value >= spec[bound] if bound == "min" else value <= spec[bound]):
                        continue
                    warnings.append(f"{name}: {metric} = {_fmt(value)} violates {bound} {_fmt(spec[bound])}: replaced")
                    del spec[bound]
                if not any(k in spec for k in ("value", "min", "max")):
                    spec = {**fresh, **({"note": spec["note"]} if "note" in spec else {})}
        specs[metric] = spec
    specs.update(old_specs)  # metrics this run does not produce: kept (they are skipped when absent)
    golden: dict[str, Any] = {"scenario": name, "plant": plant, "kind": kind}
    for key, val in (old or {}).items():
        if key not in ("scenario", "plant", "kind", "metrics"):
            golden[key] = val  # quick, note, ...
    golden["metrics"] = specs
    return golden, warnings


def format_golden(golden: dict[str, Any]) -> str:
    """JSON with one metric spec per line, so that a review diff shows exactly which expectation moved."""
    lines = ["{"]
    for key, val in golden.items():
        if key != "metrics":
            lines.append(f"  {json.dumps(key)}: {json.dumps(val, ensure_ascii=False)},")
    lines.append('  "metrics": {')
    items = list(golden["metrics"].items())
    for i, (metric, spec) in enumerate(items):
        comma = "," if i < len(items) - 1 else ""
        lines.append(f"    {json.dumps(metric)}: {json.dumps(spec, ensure_ascii=False)}{comma}")
    lines += ["  }", "}"]
    return "\n".join(lines) + "\n"


# --- running scenarios ----------------------------------------------------------------------------------


def flatten_metrics(metrics: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested metric objects become dotted keys: ``{"detection_error_px": {"max": 0.3}}`` gives
    ``detection_error_px.max``, so that each number gets its own spec and verdict."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        if isinstance(value, dict) and value:
            out.update(flatten_metrics(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _plain(value: Any) -> Any:
    """Metrics as plain JSON-able Python values (numpy scalars and arrays, tuples converted)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


@dataclass(frozen=True)
class RunResult:
    path: str
    metrics: dict[str, Any] | None
    wall_time_s: float  # build + run + metrics, not the process start-up
    error: str | None = None


def run_scenario_file(path: str) -> RunResult:
    """Load, build, run one scenario and compute its metrics. Module-level so that worker processes can run it."""
    from vsredund.build import build_loop
    from vsredund.metrics import compute_metrics

    t0 = time.perf_counter()
    try:
        traj = build_loop(load_scenario(Path(path))).run()
        metrics = flatten_metrics(_plain(compute_metrics(traj)))
    except Exception as exc:  # a crash is a result to report, not a reason to stop the other scenarios
        tb = traceback.format_exc(limit=3)
        return RunResult(path, None, time.perf_counter() - t0, f"{type(exc).__name__}: {exc}\n{tb}")
    return RunResult(path, metrics, time.perf_counter() - t0)


def run_scenarios(
    paths: Sequence[str], jobs: int = 1, on_done: Callable[[RunResult], None] | None = None
) -> dict[str, RunResult]:
    """Run every path; `jobs` > 1 uses worker processes started with "spawn" (MuJoCo/OpenGL dislike fork)."""
    results: dict[str, RunResult] = {}

    def done(r: RunResult) -> None:
        results[r.path] = r
        if on_done is not None:
            on_done(r)

    if jobs <= 1 or len(paths) <= 1:
        for p in paths:
            done(run_scenario_file(p))
        return results
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=min(jobs, len(paths)), mp_context=ctx) as pool:
        futures = {pool.submit(run_scenario_file, p): p for p in paths}
        for fut in as_completed(futures):
            try:
                done(fut.result())
            except Exception as exc:  # the worker itself died (e.g. a segfault in a native library)
                done(RunResult(futures[fut], None, float("nan"), f"worker failed: {type(exc).__name__}: {exc}"))
    return results


# --- selecting targets and checking ---------------------------------------------------------------------


@dataclass(frozen=True)
class Target:
    name: str
    path: Path
    plant: str
    kind: str  # from the scenario file; a run producing rendered-only metrics also counts as rendered
    tolerance: float
    golden_path: Path
    golden: dict[str, Any] | None
    scenario: Scenario = field(repr=False, compare=False)

    @property
    def quick(self) -> bool:
        return self.plant == "free-camera" or bool(self.golden and self.golden.get("quick"))


def select_targets(names: Iterable[str], *, quick: bool = False, golden: Path | None = None) -> list[Target]:
    """Scenarios to check: `names` (bundled names or .toml paths; all bundled ones when empty), loaded and
    paired with their golden files. ``quick`` keeps the quick subset: every free-camera scenario plus those
    whose golden file says ``"quick": true``. Raises ScenarioError/GoldenError (bad input) before any run."""
    gdir = golden or golden_dir()
    names = list(names)
    paths = [resolve_scenario(n) for n in names] if names else list(scenario_paths().values())
    targets: list[Target] = []
    seen: dict[str, Path] = {}
    for path in paths:
        scenario = load_scenario(path)
        if scenario.name in seen:
            if seen[scenario.name].resolve() == path.resolve():
                continue
            raise GoldenError(
                f"two scenarios are named {scenario.name!r} ({seen[scenario.name]} and {path}); "
                "golden files are keyed by name, so check them separately"
            )
        seen[scenario.name] = path
        gpath = gdir / f"{scenario.name}.json"
        targets.append(
            Target(
                scenario.name,
                path,
                scenario.plant,
                scenario_kind(scenario),
                scenario.tolerance,
                gpath,
                load_golden(gpath, scenario.name),
                scenario,
            )
        )
    return [t for t in targets if t.quick] if quick else targets


@dataclass
class ScenarioReport:
    name: str
    path: str
    plant: str
    kind: str
    golden_path: str
    wall_time_s: float
    status: str  # pass, regressed, no expectation, error
    results: list[MetricResult] = field(default_factory=list)  # against the golden file as it was before
    error: str | None = None
    updated: bool = False  # --update rewrote the golden file
    warnings: list[str] = field(default_factory=list)

    @property
    def regressions(self) -> list[MetricResult]:
        return [r for r in self.results if r.regressed]

    @property
    def failed(self) -> bool:
        return self.status in (FAIL, NO_EXPECTATION, ERROR)


@dataclass
class CheckReport:
    scenarios: list[ScenarioReport]
    golden_dir: str
    update: bool
    wall_time_s: float
    jobs: int

    @property
    def ok(self) -> bool:
        return not any(s.failed for s in self.scenarios)

    def counts(self) -> dict[str, int]:
        out = {PASS: 0, FAIL: 0, NO_EXPECTATION: 0, ERROR: 0}
        for s in self.scenarios:
            out[s.status] += 1
        return out


def check(
    targets: Sequence[Target],
    *,
    jobs: int = 1,
    update: bool = False,
    golden: Path | None = None,
    on_done: Callable[[ScenarioReport, int, int], None] | None = None,
) -> CheckReport:
    """Run `targets`, compare with their golden files and, with `update`, rewrite those files.

    With `update`, a scenario whose file changed still lists what moved (against the old file) but its
    status is "pass": the diff of tests/golden/ is what gets reviewed. `on_done(report, done, total)` is
    called as each scenario finishes (for a progress line)."""
    t0 = time.perf_counter()
    by_path = {str(t.path): t for t in targets}
    reports: dict[str, ScenarioReport] = {}

    def finish(r: RunResult) -> None:
        t = by_path[r.path]
        rep = ScenarioReport(t.name, r.path, t.plant, t.kind, str(t.golden_path), r.wall_time_s, PASS, error=r.error)
        if r.metrics is None:
            rep.status = ERROR
        else:
            kind = scenario_kind(t.scenario, r.metrics)
            rep.kind = kind
            if t.golden is not None:
                rep.results = compare(t.golden, r.metrics)
                rep.status = FAIL if rep.regressions else PASS
            else:
                rep.results = [
                    MetricResult(m, "", _fmt(v), NEW, "no golden file", None, v) for m, v in r.metrics.items()
                ]
                rep.status = NO_EXPECTATION
            if update:
                new, rep.warnings = updated_golden(t.golden, t.name, t.plant, kind, r.metrics, tolerance=t.tolerance)
                text = format_golden(new)
                old_text = t.golden_path.read_text(encoding="utf-8") if t.golden_path.exists() else None
                if text != old_text:
                    t.golden_path.parent.mkdir(parents=True, exist_ok=True)
                    tmp = t.golden_path.with_name(t.golden_path.name + ".tmp")
                    tmp.write_text(text, encoding="utf-8")
                    tmp.replace(t.golden_path)
                    rep.updated = True
                recheck = [x for x in compare(new, r.metrics) if x.regressed]
                if recheck:  # cannot happen by construction; say so loudly rather than pass silently
                    rep.warnings += [f"{t.name}: still regressed after --update: {x.message()}" for x in recheck]
                    rep.status = FAIL
                else:
                    rep.status = PASS
        reports[r.path] = rep
        if on_done is not None:
            on_done(rep, len(reports), len(targets))

    run_scenarios([str(t.path) for t in targets], jobs=jobs, on_done=finish)
    ordered = [reports[str(t.path)] for t in targets]
    return CheckReport(ordered, str(golden or golden_dir()), update, time.perf_counter() - t0, jobs)


# --- reports --------------------------------------------------------------------------------------------


def report_dict(report: CheckReport) -> dict[str, Any]:
    """check-report.json: every scenario with its status, wall time and every metric's verdict."""
    return {
        "ok": report.ok,
        "update": report.update,
        "golden_dir": report.golden_dir,
        "jobs": report.jobs,
        "wall_time_s": report.wall_time_s,
        "counts": report.counts(),
        "scenarios": [
            {
                "name": s.name,
                "path": s.path,
                "plant": s.plant,
                "kind": s.kind,
                "golden": s.golden_path,
                "status": s.status,
                "updated": s.updated,
                "wall_time_s": s.wall_time_s,
                "error": s.error,
                "warnings": s.warnings,
                "regressions": [r.metric for r in s.regressions],
                "metrics": [
                    {
                        "metric": r.metric,
                        "verdict": r.verdict,
                        "expected": r.spec,
                        "expected_text": r.expected,
                        "measured": r.value,
                        "detail": r.detail,
                    }
                    for r in s.results
                ],
            }
            for s in report.scenarios
        ],
    }


def junit_xml(report: CheckReport) -> str:
    """check-report.xml: one <testcase> per scenario, one <failure> per regressed metric (or one for a
    missing golden file), an <error> for a run that crashed. The suite's ``failures`` attribute counts failed
    test cases (the JUnit convention), not <failure> elements."""
    counts = report.counts()
    suite = ET.Element(
        "testsuite",
        name="vsredund-check",
        tests=str(len(report.scenarios)),
        failures=str(counts[FAIL] + counts[NO_EXPECTATION]),
        errors=str(counts[ERROR]),
        skipped="0",
        time=f"{report.wall_time_s:.3f}",
    )
    for s in report.scenarios:
        case = ET.SubElement(
            suite,
            "testcase",
            classname=f"vsredund.check.{s.plant}",
            name=s.name,
            time=f"{s.wall_time_s:.3f}" if math.isfinite(s.wall_time_s) else "0",
        )
        if s.status == ERROR:
            el = ET.SubElement(
                case, "error", type="run-error", message=(s.error or "").splitlines()[0] if s.error else ""
            )
            el.text = s.error
        elif s.status == NO_EXPECTATION:
            el = ET.SubElement(case, "failure", type="no-expectation", message=f"no golden file {s.golden_path}")
            el.text = "run `vsredund check --update` and review the new file"
        else:
            for r in s.regressions:
                el = ET.SubElement(case, "failure", type="regression", message=r.message())
                el.text = json.dumps({"metric": r.metric, "expected": r.spec, "measured": r.value}, default=str)
        out = ET.SubElement(case, "system-out")
        out.text = f"wall time {s.wall_time_s:.3f} s; golden {s.golden_path}" + "".join(f"\n{w}" for w in s.warnings)
    root = ET.Element("testsuites", name="vsredund-check", tests=suite.get("tests", "0"))
    root.set("failures", suite.get("failures", "0"))
    root.set("errors", suite.get("errors", "0"))
    root.append(suite)
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write_reports(report: CheckReport, directory: Path) -> list[Path]:
    directory.mkdir(parents=True, exist_ok=True)
    json_path, xml_path = directory / "check-report.json", directory / "check-report.xml"
    json_path.write_text(json.dumps(report_dict(report), indent=2, default=str) + "\n", encoding="utf-8")
    xml_path.write_text(junit_xml(report), encoding="utf-8")
    return [json_path, xml_path]


def format_table(rows: Sequence[Sequence[str]], header: Sequence[str]) -> str:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()  # noqa: E731
    return "\n".join([line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)])


def metric_table(report: CheckReport) -> str:
    """scenario, metric, expected, measured, verdict: every compared metric of every scenario."""
    rows = []
    for s in report.scenarios:
        if s.status == ERROR:
            rows.append([s.name, "(run)", "", "", "ERROR"])
        for r in s.results:
            rows.append([s.name, r.metric, r.expected, r.measured, r.verdict])
    return format_table(rows, ["scenario", "metric", "expected", "measured", "verdict"])


def summary_table(report: CheckReport) -> str:
    """scenario, plant, kind, status, wall time."""
    rows = []
    for s in report.scenarios:
        status = s.status + (" (golden updated)" if s.updated else "")
        rows.append([s.name, s.plant, s.kind, status, f"{s.wall_time_s:.2f}"])
    return format_table(rows, ["scenario", "plant", "kind", "status", "wall time [s]"])
