"""Golden files: where they live, their schema, loading with validation, and writing them for review.

One JSON file per scenario, ``<golden dir>/<scenario name>.json`` (default dir ``tests/golden``), keyed by
the scenario's ``name`` (not its file path), so a scenario copied elsewhere still finds its expectations::

    {
      "scenario": "paper-case2b",        # must equal the scenario's name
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

A metric's *spec* is one of ``{"equals": X}``, ``{"value": v, "abs": a, "rel": r}`` (either tolerance may be
omitted), ``{"min": lo}`` / ``{"max": hi}`` (alone or with ``value``) or ``{"ignore": true}``; ``"note"`` is
allowed in every spec. What each one accepts is :mod:`vsredund.check.compare`'s business.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

from vsredund.check.values import is_number
from vsredund.errors import VsredundError
from vsredund.metrics import current_metric
from vsredund.resources import package_dir, source_checkout

DETERMINISTIC, RENDERED = "deterministic", "rendered"
SPEC_KEYS = ("equals", "value", "abs", "rel", "min", "max", "ignore", "note")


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


def validate_spec(source: str, metric: str, spec: Any) -> None:
    """GoldenError, naming `source` and `metric`, unless `spec` is one of the forms in the module docstring."""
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
        if key in spec and not is_number(spec[key]):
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
        raise GoldenError(f'{path}: "scenario" is {golden.get("scenario")!r}, expected {name!r} (the scenario name)')
    if "quick" in golden and not isinstance(golden["quick"], bool):
        raise GoldenError(f'{path}: "quick" must be true or false')
    golden["metrics"] = _current_names(path, golden["metrics"])
    for metric, spec in golden["metrics"].items():
        validate_spec(str(path), metric, spec)
    return golden


def _current_names(path: Path, specs: dict[str, Any]) -> dict[str, Any]:
    """`specs` with the metrics vsredund 0.1.0 named otherwise under today's names (same order), with a
    FutureWarning: a user's golden file keeps comparing until the next release, and ``--update`` rewrites it."""
    renamed = {old: new for old in specs if (new := current_metric(old)) is not None}
    if not renamed:
        return specs
    for old, new in renamed.items():
        if new in specs:
            raise GoldenError(f"{path}: metric {old!r} is the old name of {new!r}, which the file lists too")
    pairs = ", ".join(f"{old} → {new}" for old, new in renamed.items())
    warnings.warn(
        f"{path}: metric names of vsredund 0.1.0 compared under today's names ({pairs}); `vsredund check "
        "--update` rewrites the file: this reading goes in the next release",
        FutureWarning,
        stacklevel=3,
    )
    return {renamed.get(metric, metric): spec for metric, spec in specs.items()}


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


def write_golden(path: Path, golden: dict[str, Any]) -> bool:
    """Write `golden` to `path` unless the file already holds exactly that text; True when it was written.

    Written to a temporary file first and renamed, so an interrupted update never leaves half a file."""
    text = format_golden(golden)
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return False
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return True
