"""The machinery of validated, frozen config sections: one declaration per key (type, default, unit, range, doc).

A section is a frozen dataclass whose fields are declared with :func:`setting`. Its ``__post_init__`` coerces
and checks every field against its annotation and its declared range, so a section made in code (or by
``dataclasses.replace``) is checked exactly like one read from a file; the TOML loader only adds the file's
name to the message. The same declarations generate the docs' scenario key table (:func:`describe`).
"""

from __future__ import annotations

import dataclasses
import functools
import typing
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar, NamedTuple, TypeVar

from vsredund.config.convert import (
    ConfigError,
    Vec6,
    did_you_mean,
    short,
    strip_optional,
    to_bool,
    to_enum,
    to_float,
    to_int,
    to_numbers,
    to_str,
    to_strings,
)
from vsredund.config.plant import PlantRef, to_plant

__all__ = [
    "NON_NEGATIVE",
    "POSITIVE",
    "ConfigError",
    "KeyDoc",
    "Range",
    "Section",
    "Vec6",
    "describe",
    "internal",
    "setting",
    "toml_key",
]


@dataclass(frozen=True)
class Range:
    """low < value < high, with either end optionally included; None leaves that side open-ended."""

    low: float | None = None
    high: float | None = None
    low_included: bool = False
    high_included: bool = False

    def accepts(self, value: float) -> bool:
        if self.low is not None and not (value > self.low or (self.low_included and value == self.low)):
            return False
        return self.high is None or value < self.high or (self.high_included and value == self.high)

    def text(self, name: str) -> str:
        if self.high is None and self.low is not None:  # the common one-sided case reads as "> 0"
            return f"{'>=' if self.low_included else '>'} {self.low:g}"
        parts = []
        if self.low is not None:
            parts.append(f"{self.low:g} {'<=' if self.low_included else '<'} ")
        parts.append(name)
        if self.high is not None:
            parts.append(f" {'<=' if self.high_included else '<'} {self.high:g}")
        return "".join(parts)


POSITIVE = Range(low=0.0)
NON_NEGATIVE = Range(low=0.0, low_included=True)


def setting(
    default: Any,
    doc: str,
    *,
    key: str | None = None,
    unit: str = "",
    valid: Range | None = None,
    required: bool = False,
    default_text: str | None = None,
) -> Any:
    """Declare one key of a section. `key` is the TOML name when it differs from the field's (e.g. ``dt``);
    `valid` is the accepted range of a number; `default_text` documents a default resolved later (None)."""
    metadata = {
        "doc": doc,
        "key": key,
        "unit": unit,
        "range": valid,
        "required": required,
        "default_text": default_text,
    }
    if required:
        return field(metadata=metadata)
    return field(default=default, metadata=metadata)


def toml_key(f: dataclasses.Field[Any]) -> str:
    return f.metadata.get("key") or f.name


def internal(default: Any = None) -> Any:
    """A field that is not a TOML key (e.g. where the scenario was read from): not validated, not written."""
    return field(default=default, compare=False, metadata={"internal": True})


_T = TypeVar("_T")


def _per_class(fn: Callable[[Any], _T]) -> Callable[[Any], _T]:
    """Memoise a function of a section class: what it derives from the declarations never changes."""
    cache: dict[type, _T] = {}

    def cached(cls: Any) -> _T:
        value = cache.get(cls)
        if value is None:
            value = cache[cls] = fn(cls)
        return value

    return functools.update_wrapper(cached, fn)


@_per_class
def _settings(cls: type) -> tuple[dataclasses.Field[Any], ...]:
    """The key fields of a section class, computed once per class (a sweep builds thousands of sections)."""
    return tuple(f for f in dataclasses.fields(cls) if not f.metadata.get("internal"))


@_per_class
def _hints(cls: type) -> dict[str, Any]:
    """The resolved annotations of a section class, computed once per class."""
    return typing.get_type_hints(cls)


@_per_class
def _defaults(cls: type) -> dict[str, Any]:
    """{field name: declared default} of a section class (fields without a plain default are left out)."""
    return {f.name: f.default for f in _settings(cls) if f.default is not dataclasses.MISSING}


class _Slot(NamedTuple):
    """How one key of a section class is checked, resolved once per class: the per-value work is a call."""

    name: str  # the field's name
    key: str  # its TOML name
    where: str  # how messages name the key ("[controller] gain")
    coerce: Callable[[str, Any], Any]  # (where, value) -> the value as the annotation wants it
    range: Range | None


@_per_class
def _slots(cls: type[Section]) -> tuple[_Slot, ...]:
    hints = _hints(cls)
    return tuple(
        _Slot(f.name, toml_key(f), cls.where(toml_key(f)), _coercer(hints[f.name]), f.metadata.get("range"))
        for f in _settings(cls)
    )


def type_text(tp: Any) -> str:
    """How a type reads in error messages and the docs' key table."""
    tp, _ = strip_optional(tp)
    if isinstance(tp, type) and issubclass(tp, Enum):
        text = " | ".join(repr(m.value) for m in tp)
    elif tp is PlantRef:
        text = "'free-camera' | robot name | robot folder path"
    elif tp is float:
        text = "number"
    elif tp is int:
        text = "integer"
    elif tp is str:
        text = "string"
    elif tp is bool:
        text = "true | false"
    elif tp == Vec6:
        text = "6 numbers"
    elif tp == tuple[str, ...]:
        text = "list of strings"
    elif typing.get_origin(tp) is tuple and _section_items(tp) is not None:
        text = "array of tables"
    elif typing.get_origin(tp) is tuple:
        text = "list of numbers"
    else:
        text = getattr(tp, "__name__", str(tp))
    return text


@functools.cache
def _coercer(tp: Any) -> Callable[[str, Any], Any]:
    """The function that turns a value into what annotation `tp` wants (enum member, float, tuple) or raises a
    ConfigError naming `where`; chosen once per annotation, so checking a value does no type introspection."""
    inner, optional = strip_optional(tp)
    convert = _converter(inner)
    expected = type_text(inner)

    def coerce(where: str, value: Any) -> Any:
        if value is None:
            if optional:
                return None
            raise ConfigError(f"{where} must be {expected}, got None")
        return convert(where, value)

    return coerce


def _converter(tp: Any) -> Callable[[str, Any], Any]:
    """The converter of a non-None value for the (non-optional) annotation `tp`."""
    if isinstance(tp, type) and issubclass(tp, Enum):
        return functools.partial(to_enum, tp)
    if tp is PlantRef:
        return to_plant
    simple = {str: to_str, bool: to_bool, int: to_int, float: to_float, tuple[str, ...]: to_strings}
    if tp in simple:
        return simple[tp]
    if typing.get_origin(tp) is tuple and _section_items(tp) is not None:
        return functools.partial(_coerce_sections, _section_items(tp))
    if typing.get_origin(tp) is tuple:
        return functools.partial(to_numbers, tp == Vec6)
    if isinstance(tp, type) and issubclass(tp, Section):
        return functools.partial(_to_section, tp)
    raise TypeError(f"unsupported config type {tp!r}")  # a declaration bug, not user input


def _to_section(tp: type[Section], where: str, value: Any) -> Any:
    if isinstance(value, tp):
        return value
    if isinstance(value, Mapping):
        return tp.from_mapping(value)
    raise ConfigError(f"{where} must be a table, got {short(value)}")


def _section_items(tp: Any) -> Any:
    """The Section type T of ``tuple[T, ...]`` (an array of tables, ``[[name]]`` in TOML), else None."""
    args = typing.get_args(tp)
    if len(args) == 2 and args[1] is Ellipsis and isinstance(args[0], type) and issubclass(args[0], Section):
        return args[0]
    return None


def _coerce_sections(item: Any, where: str, value: Any) -> tuple[Any, ...]:
    """An array of tables as a tuple of validated sections; each error names the entry (``[[obstacles]] #2``)."""
    if not isinstance(value, list | tuple):
        raise ConfigError(f"{where} must be an array of tables ([[{item.TABLE}]] entries), got {short(value)}")
    out = []
    for i, entry in enumerate(value):
        if isinstance(entry, item):
            out.append(entry)
        elif isinstance(entry, Mapping):
            try:
                out.append(item.from_mapping(entry))
            except ConfigError as exc:
                raise ConfigError(f"{where} #{i}: {exc}") from None
        else:
            raise ConfigError(f"{where} #{i} must be a table, got {short(entry)}")
    return tuple(out)


def _must(rng: Range, key: str) -> str:
    text = rng.text(key)
    return f"be {text}" if text[0] in "<>" else f"satisfy {text}"


class Section:
    """Base of every config section: validates its fields on construction (frozen dataclasses only).

    ``TABLE`` is the section's TOML table (``""`` for the top level); error messages start with it.
    Subclasses add cross-field checks in :meth:`check`.
    """

    TABLE: ClassVar[str] = ""
    # former key names → what replaced them, so an old file gets a pointer rather than "unknown key"
    RENAMED: ClassVar[Mapping[str, str]] = {}

    def __post_init__(self) -> None:
        for slot in _slots(type(self)):
            self._set(slot, getattr(self, slot.name))
        self.check()

    def _set(self, slot: _Slot, value: Any) -> None:
        """Store `value` in the slot's field as its annotation wants it, after checking its type and range."""
        coerced = slot.coerce(slot.where, value)
        rng = slot.range
        if rng is not None and coerced is not None and not rng.accepts(coerced):
            raise ConfigError(f"{slot.where} must {_must(rng, slot.key)}, got {coerced!r}")
        object.__setattr__(self, slot.name, coerced)

    def is_default(self, name: str) -> bool:
        """Whether field `name` still has its declared default (for keys that only act in some cases)."""
        return bool(getattr(self, name) == _defaults(type(self)).get(name, dataclasses.MISSING))

    def check(self) -> None:
        """Cross-field rules of the section (override); raise ConfigError via :meth:`fail`."""

    @classmethod
    def where(cls, key: str) -> str:
        return f"[{cls.TABLE}] {key}" if cls.TABLE else key

    def fail(self, key: str, message: str) -> typing.NoReturn:
        raise ConfigError(f"{self.where(key)} {message}")

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any], **internal_fields: Any) -> Any:
        """Build from a {toml key: value} table; unknown keys are refused, naming the known ones."""
        by_key = cls._field_names(values)
        for f in _settings(cls):
            if f.metadata.get("required") and toml_key(f) not in values:
                raise ConfigError(f"{cls.where(toml_key(f))} is required ({f.metadata['doc']})")
        return cls(**{by_key[k]: v for k, v in values.items()}, **internal_fields)

    def with_keys(self, changes: Mapping[str, Any]) -> Any:
        """A validated copy with some keys (TOML names) set; unknown keys are refused as by
        :meth:`from_mapping`. The fields not named keep their (already validated) values, so only the changed
        ones are converted again, then the section's cross-field rules run."""
        by_key = self._known(changes)
        copy = object.__new__(type(self))  # frozen: the fields not named cannot have changed since they were checked
        copy.__dict__.update(self.__dict__)
        for key, value in changes.items():
            copy._set(by_key[key], value)
        copy.check()
        return copy

    @classmethod
    def _field_names(cls, keys: Iterable[str]) -> dict[str, str]:
        """{toml key: field name} of the section, after refusing any key it does not have."""
        return {key: slot.name for key, slot in cls._known(keys).items()}

    @classmethod
    def _known(cls, keys: Iterable[str]) -> dict[str, _Slot]:
        """{toml key: slot} of the section, after refusing any of `keys` it does not have."""
        by_key = {slot.key: slot for slot in _slots(cls)}
        unknown = [k for k in keys if k not in by_key]
        renamed = [k for k in unknown if k in cls.RENAMED]
        if renamed:
            raise ConfigError(f"{cls.where(renamed[0])} was renamed: use {cls.RENAMED[renamed[0]]}")
        if unknown:
            known = ", ".join(by_key)
            hint = did_you_mean(unknown[0], list(by_key))
            hint = f", {hint}" if hint else ""
            raise ConfigError(f"{cls.where(unknown[0])}: unknown key{hint} (known keys: {known})")
        return by_key

    def to_mapping(self, keys: Collection[str] | None = None) -> dict[str, Any]:
        """{toml key: value} with enums as their strings and tuples as lists: the resolved config as data
        (only `keys`, when given)."""
        slots = _slots(type(self))
        return {s.key: _plain(getattr(self, s.name)) for s in slots if keys is None or s.key in keys}


def _plain(value: Any) -> Any:
    if isinstance(value, Section):
        return value.to_mapping()
    if isinstance(value, Enum):
        return value.value
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


class KeyDoc(NamedTuple):
    """One documented key: what the docs' key table shows."""

    key: str
    type: str
    unit: str
    default: str
    valid: str  # the accepted range of a number, "" when any value of the type is accepted
    doc: str


def describe(cls: type[Section]) -> list[KeyDoc]:
    """Every key of a section (nested sections excepted), for generated documentation."""
    rows = []
    hints = _hints(cls)
    for f in _settings(cls):
        tp = hints[f.name]
        inner, _ = strip_optional(tp)
        if (isinstance(inner, type) and issubclass(inner, Section)) or _section_items(inner) is not None:
            continue
        if f.metadata.get("required"):
            default = "required"
        elif f.metadata.get("default_text"):
            default = f.metadata["default_text"]
        else:
            d = f.default
            default = "none" if d is None else repr(d.value if isinstance(d, Enum) else d)
        rng: Range | None = f.metadata.get("range")
        valid = "" if rng is None else rng.text(toml_key(f))
        rows.append(KeyDoc(toml_key(f), type_text(tp), f.metadata.get("unit", ""), default, valid, f.metadata["doc"]))
    return rows
