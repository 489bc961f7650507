"""What a config value may be: the checks and conversions of one TOML value to what a key's annotation wants
(an enum member, a finite float, a tuple of numbers or strings), each refusing with a :class:`ConfigError`
that names the key (`where`). :mod:`vsredund.config.fields` picks them per annotation and adds the sections.
"""

from __future__ import annotations

import difflib
import math
import types
import typing
from collections.abc import Callable, Iterable
from enum import Enum
from typing import Any

from vsredund.errors import ScenarioError

__all__ = [
    "ConfigError",
    "Vec6",
    "did_you_mean",
    "short",
    "strip_optional",
    "to_bool",
    "to_enum",
    "to_float",
    "to_int",
    "to_numbers",
    "to_str",
    "to_strings",
]

Vec6 = tuple[float, float, float, float, float, float]  # (t [m], θu [deg]) or (v [m/s], ω [deg/s])


class ConfigError(ScenarioError):
    """A config value is refused; the message names the table and key (``[controller] gain ...``)."""


def strip_optional(tp: Any) -> tuple[Any, bool]:
    """(T, True) for ``T | None``, else (tp, False)."""
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(typing.get_args(tp)) == 2:
            return args[0], True
    return tp, False


def _finite_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def to_enum(tp: type[Enum], where: str, value: Any) -> Any:
    try:
        return tp(value)
    except ValueError:
        choices = ", ".join(repr(m.value) for m in tp)
        raise ConfigError(f"{where} = {value!r} is not one of {choices}") from None


def to_str(where: str, value: Any) -> str:
    if not isinstance(value, str):
        raise ConfigError(f"{where} must be a string, got {value!r}")
    return value


def to_bool(where: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"{where} must be true or false, got {value!r}")
    return value


def to_int(where: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where} must be an integer, got {value!r}")
    return value


def to_float(where: str, value: Any) -> float:
    if not _finite_number(value):
        raise ConfigError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def to_strings(where: str, value: Any) -> tuple[str, ...]:
    if not isinstance(value, list | tuple) or not all(isinstance(v, str) for v in value):
        raise ConfigError(f"{where} must be a list of strings, got {short(value)}")
    return tuple(value)


def to_numbers(six: bool, where: str, value: Any) -> tuple[float, ...]:
    ok = isinstance(value, list | tuple) and all(_finite_number(v) for v in value)
    if not ok or len(value) == 0 or (six and len(value) != 6):
        what = "a list of 6 finite numbers" if six else "a non-empty list of finite numbers"
        raise ConfigError(f"{where} must be {what}, got {short(value)}")
    return tuple(float(v) for v in value)


def short(value: Any) -> str:
    """The value as a message shows it: its repr, cut at 80 characters."""
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def did_you_mean(word: str, known: Iterable[str], shown: Callable[[str], str] = repr, n: int = 3) -> str:
    """ "did you mean 'side'?" (or "'a' or 'b'") when `word` is close to some of `known` (difflib's ratio
    >= 0.6), else "": the one wording of every misspelt name's hint (keys, tables, scenarios, sweeps)."""
    close = difflib.get_close_matches(word, list(known), n=n)
    return f"did you mean {' or '.join(shown(c) for c in close)}?" if close else ""
