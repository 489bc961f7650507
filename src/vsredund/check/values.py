"""Metric values as the check sees them: plain JSON values, nested objects flattened to dotted names, and a
short text for tables and messages."""

from __future__ import annotations

import json
from typing import Any

import numpy as np


def is_number(x: Any) -> bool:
    """An int or a float, not a bool (``True`` is not the count 1 here)."""
    return isinstance(x, int | float) and not isinstance(x, bool)


def sig(x: float, digits: int) -> float:
    """`x` rounded to `digits` significant digits (golden files store six: enough for a 0.1 % tolerance)."""
    return float(f"{x:.{digits}g}")


def fmt(x: Any) -> str:
    """A value for humans: floats to six significant digits, long JSON cut at 60 characters."""
    if isinstance(x, bool) or x is None:
        return json.dumps(x)
    if isinstance(x, float):
        return f"{x:.6g}"
    if isinstance(x, int):
        return str(x)
    text = json.dumps(x, ensure_ascii=False)
    return text if len(text) <= 60 else text[:57] + "..."


def plain(value: Any) -> Any:
    """Metrics as plain JSON-able Python values (numpy scalars and arrays, tuples converted)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple | list):
        return [plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    return value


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
