"""Default tolerances: the spec ``--update`` writes for a metric the golden file does not have yet.

They depend on the kind of run. Free-camera and kinematic arm runs are deterministic (bit-identical on
re-run), so the tolerances only absorb harmless floating-point changes (another BLAS, a reordered sum):
counts move by at most 1–2 iterations, floats by 0.1 %. Rendered runs (a ``[vision] features = "rendered"``
table, or metrics such as ``detection_error_px``) go through a rasteriser and a corner detector and get
looser tolerances. ``tests/golden/README.md`` gives the reasons for each number.
"""

from __future__ import annotations

import math
from typing import Any

from vsredund.check.golden import DETERMINISTIC, RENDERED
from vsredund.check.values import is_number, sig
from vsredund.config import FeatureSource, Scenario

RENDERED_METRIC_KEYS = ("detection_error_px",)  # a metric that only rendered runs produce


def scenario_kind(scenario: Scenario, metrics: dict[str, Any] | None = None) -> str:
    """ "rendered" when features come from rendered images, else "deterministic" (free camera, kinematic arm)."""
    if scenario.features is FeatureSource.RENDERED:
        return RENDERED
    if metrics is not None and any(k.split(".")[0] in RENDERED_METRIC_KEYS for k in metrics):
        return RENDERED
    return DETERMINISTIC


def default_spec(metric: str, value: Any, kind: str, *, converged: bool, tolerance: float) -> dict[str, Any]:
    """The spec `--update` writes for a metric the golden file does not have yet.

    Deterministic runs: counts ±2 iterations (``iterations``), ±1 (``secondary_active_iterations``),
    exact for other integers; ``secondary_share`` ±0.002; other floats ±0.1 % (at least 1e-9, so that
    round-off around zero passes); for a converged run the final and minimum ‖e‖ only need to stay below
    the scenario's tolerance. Rendered runs: iterations ±5 % (at least 10), other counts ±10 % (at least 5),
    ``secondary_share`` ±0.02, floats ±5 % (at least 1e-6), pixel errors (``*_px*``) an upper bound of twice
    the measured value (at least 0.1 px), margins (joint, occlusion) a lower bound of half the measured one. Everything
    else (bools, strings, lists, null) must be equal.
    """
    rendered = kind == RENDERED
    if metric in ("final_error_norm", "min_error_norm") and converged:
        return {"max": tolerance}
    if not is_number(value) or (isinstance(value, float) and not math.isfinite(value)):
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
    v = sig(float(value), 6)
    if metric == "secondary_share":
        return {"value": v, "abs": 0.02 if rendered else 0.002}
    # margins first: min_occlusion_margin_px is a pixel quantity where larger is safer, not an error
    if "margin" in metric and rendered and value > 0:
        return {"min": sig(0.5 * value, 2)}
    if "_px" in metric and rendered:
        return {"max": sig(max(0.1, 2.0 * abs(value)), 2)}
    rel, floor = (0.05, 1e-6) if rendered else (1e-3, 1e-9)
    if rel * abs(v) < floor:
        return {"value": v, "abs": floor}
    return {"value": v, "rel": rel}
