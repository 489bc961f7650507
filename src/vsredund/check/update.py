"""``--update``: a golden file rewritten from measured values, for review as a diff.

New metrics get the default spec (:mod:`vsredund.check.policy`); ``equals``/``value`` are replaced by the
measured value; hand-set tolerances (``abs``, ``rel``, ``note``, ``ignore``, ``quick``) are kept; a
``min``/``max`` bound the new value violates is replaced (and a warning says so); a metric the run no longer
produces is dropped (with a warning), since the check would count it as missing. An updated file therefore
always passes against the run it came from, and every change shows in the diff.
"""

from __future__ import annotations

from typing import Any

from vsredund.check.policy import default_spec
from vsredund.check.values import fmt, is_number, sig


def _refreshed(
    name: str, metric: str, spec: dict[str, Any], value: Any, fresh: dict[str, Any], warnings: list[str]
) -> dict[str, Any]:
    """An existing spec moved to the measured `value`, keeping what was set by hand (see the module docstring)."""
    spec = dict(spec)
    if spec.get("ignore"):
        return spec
    if "equals" in spec:
        spec["equals"] = value
        return spec
    keep_note = {"note": spec["note"]} if "note" in spec else {}
    if not is_number(value):
        warnings.append(f"{name}: {metric} is now {fmt(value)}, not a number: spec replaced by the default")
        return {**fresh, **keep_note}
    if "value" in spec:
        spec["value"] = value if isinstance(value, int) else sig(float(value), 6)
    for bound in ("min", "max"):
        if bound not in spec or (value >= spec[bound] if bound == "min" else value <= spec[bound]):
            continue
        warnings.append(f"{name}: {metric} = {fmt(value)} violates {bound} {fmt(spec[bound])}: replaced")
        del spec[bound]
    if not any(k in spec for k in ("value", "min", "max")):
        return {**fresh, **keep_note}
    return spec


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
        old_spec = old_specs.pop(metric, None)
        specs[metric] = fresh if old_spec is None else _refreshed(name, metric, old_spec, value, fresh, warnings)
    warnings += [f"{name}: {m} is no longer produced by the run: removed from the golden file" for m in old_specs]
    golden: dict[str, Any] = {"scenario": name, "plant": plant, "kind": kind}
    for key, val in (old or {}).items():
        if key not in ("scenario", "plant", "kind", "metrics"):
            golden[key] = val  # quick, note, ...
    golden["metrics"] = specs
    return golden, warnings
