"""Validated frozen-dataclass configuration: field declarations, range checks, mapping I/O.

Declare fields with ``number``, ``integer``, ``choice``, ``numbers``, ``pairs``, ``text``,
``flag`` (each carries its allowed range and unit in the field metadata), subclass ``Config``, and
get: validation on construction (``__post_init__``), ``from_mapping`` that rejects unknown keys
with a suggestion, and ``to_mapping`` for JSON/TOML output. Errors are ``ConfigError`` (a
``ValueError``) naming the dotted key and the allowed range.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar, TypeVar

T = TypeVar("T", bound="Config")


class ConfigError(ValueError):
    """A configuration value is unknown, missing, of the wrong type or out of range."""


def _meta(kind: str, doc: str, **kw: Any) -> dict[str, Any]:
    return {"kind": kind, "doc": doc, **kw}


def number(
    default: float | None = None,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    unit: str = "",
    doc: str = "",
    optional: bool = False,
) -> Any:
    """A float field in ``[lo, hi]`` (``lo_open``/``hi_open`` exclude the bound)."""
    md = _meta("number", doc, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, unit=unit, optional=optional)
    if default is None and not optional:
        return dataclasses.field(metadata=md)
    return dataclasses.field(default=default, metadata=md)


def integer(default: int | None = None, *, lo: int | None = None, hi: int | None = None, doc: str = "") -> Any:
    """An int field in ``[lo, hi]``."""
    md = _meta("integer", doc, lo=lo, hi=hi, lo_open=False, hi_open=False, unit="", optional=False)
    if default is None:
        return dataclasses.field(metadata=md)
    return dataclasses.field(default=default, metadata=md)


def choice(default: str | None, choices: Sequence[str], *, doc: str = "") -> Any:
    """A string field restricted to ``choices``."""
    md = _meta("choice", doc, choices=tuple(choices))
    if default is None:
        return dataclasses.field(metadata=md)
    return dataclasses.field(default=default, metadata=md)


def text(default: str | None = None, *, doc: str = "", optional: bool = True) -> Any:
    """A free string field (e.g. a file name); ``None`` allowed when optional."""
    return dataclasses.field(default=default, metadata=_meta("text", doc, optional=optional))


def flag(default: bool, *, doc: str = "") -> Any:
    """A boolean field."""
    return dataclasses.field(default=default, metadata=_meta("flag", doc))


def numbers(
    default: Sequence[float] | None = None,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
    hi_open: bool = False,
    min_len: int = 1,
    max_len: int | None = None,
    unit: str = "",
    doc: str = "",
    optional: bool = False,
) -> Any:
    """A tuple-of-floats field, each element in ``[lo, hi]``."""
    md = _meta("numbers", doc, lo=lo, hi=hi, lo_open=lo_open, hi_open=hi_open, unit=unit,
               min_len=min_len, max_len=max_len, optional=optional)
    if default is None and not optional:
        return dataclasses.field(metadata=md)
    return dataclasses.field(default=None if default is None else tuple(default), metadata=md)


def pairs(default: Sequence[Sequence[float]] | None = None, *, doc: str = "", optional: bool = True) -> Any:
    """A tuple of ``(x, y)`` float pairs (e.g. a short curve)."""
    md = _meta("pairs", doc, optional=optional)
    value = None if default is None else tuple(tuple(p) for p in default)
    return dataclasses.field(default=value, metadata=md)


def _range_text(md: Mapping[str, Any]) -> str:
    lo, hi = md.get("lo"), md.get("hi")
    unit = f" {md['unit']}" if md.get("unit") else ""
    left = "" if lo is None else (f"{lo} < " if md.get("lo_open") else f"{lo} <= ")
    right = "" if hi is None else (f" < {hi}" if md.get("hi_open") else f" <= {hi}")
    if not left and not right:
        return f"any finite number{unit}"
    return f"{left}value{right}{unit}"


def _in_range(v: float, md: Mapping[str, Any]) -> bool:
    lo, hi = md.get("lo"), md.get("hi")
    if lo is not None and (v <= lo if md.get("lo_open") else v < lo):
        return False
    return not (hi is not None and (v >= hi if md.get("hi_open") else v > hi))


def _as_float(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{key} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ConfigError(f"{key} = {value!r} is out of range: allowed a finite number")
    return v


def _check_field(key: str, value: Any, md: Mapping[str, Any]) -> Any:
    """Validate and normalise one value; returns what the frozen dataclass stores."""
    kind = md["kind"]
    if value is None:
        if md.get("optional"):
            return None
        raise ConfigError(f"{key} is required")
    if kind == "number":
        v = _as_float(key, value)
        if not _in_range(v, md):
            raise ConfigError(f"{key} = {value!r} is out of range: allowed {_range_text(md)}")
        return v
    if kind == "integer":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key} must be an integer, got {value!r}")
        if not _in_range(value, md):
            raise ConfigError(f"{key} = {value!r} is out of range: allowed {_range_text(md)}")
        return value
    if kind == "choice":
        if value not in md["choices"]:
            raise ConfigError(f"{key} = {value!r} is not allowed: allowed one of {list(md['choices'])}")
        return value
    if kind == "text":
        if not isinstance(value, str):
            raise ConfigError(f"{key} must be a string, got {value!r}")
        return value
    if kind == "flag":
        if not isinstance(value, bool):
            raise ConfigError(f"{key} must be true or false, got {value!r}")
        return value
    if kind == "numbers":
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            raise ConfigError(f"{key} must be a list of numbers, got {value!r}")
        n_min, n_max = md["min_len"], md["max_len"]
        if len(value) < n_min or (n_max is not None and len(value) > n_max):
            length = f"{n_min}" if n_max == n_min else f"{n_min}..{n_max if n_max is not None else 'any'}"
            raise ConfigError(f"{key} has {len(value)} values: allowed {length}")
        out = []
        for k, item in enumerate(value):
            v = _as_float(f"{key}[{k}]", item)
            if not _in_range(v, md):
                raise ConfigError(f"{key}[{k}] = {item!r} is out of range: allowed {_range_text(md)}")
            out.append(v)
        return tuple(out)
    if kind == "pairs":
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) < 2:
            raise ConfigError(f"{key} must be a list of at least two [x, y] pairs, got {value!r}")
        out_pairs = []
        for k, item in enumerate(value):
            if isinstance(item, (str, bytes)) or not isinstance(item, Sequence) or len(item) != 2:
                raise ConfigError(f"{key}[{k}] must be an [x, y] pair, got {item!r}")
            out_pairs.append((_as_float(f"{key}[{k}][0]", item[0]), _as_float(f"{key}[{k}][1]", item[1])))
        return tuple(out_pairs)
    raise AssertionError(kind)


@dataclasses.dataclass(frozen=True)
class Config:
    """Base class: validates every declared field on construction, then ``check()``."""

    section: ClassVar[str] = ""

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if "kind" not in f.metadata:
                continue
            key = f"{self.section}.{f.name}" if self.section else f.name
            object.__setattr__(self, f.name, _check_field(key, getattr(self, f.name), f.metadata))
        self.check()

    def check(self) -> None:
        """Cross-field checks of a subclass (raise ``ConfigError``)."""

    def key(self, name: str) -> str:
        return f"{self.section}.{name}" if self.section else name

    @classmethod
    def field_names(cls) -> list[str]:
        return [f.name for f in dataclasses.fields(cls)]

    @classmethod
    def from_mapping(cls: type[T], mapping: Mapping[str, Any] | T | None, prefix: str | None = None) -> T:
        """Build from a mapping; unknown keys raise ``ConfigError`` naming the key and a close match."""
        if isinstance(mapping, cls):
            return mapping
        if mapping is None:
            mapping = {}
        if not isinstance(mapping, Mapping):
            raise ConfigError(f"{prefix or cls.section or cls.__name__} must be a table/mapping, got {mapping!r}")
        where = prefix if prefix is not None else cls.section
        reject_unknown(mapping, cls.field_names(), where)
        kwargs = {}
        for f in dataclasses.fields(cls):
            if f.name not in mapping:
                continue
            value = mapping[f.name]
            sub = f.metadata.get("config")
            if sub is not None:
                value = sub.from_mapping(value, f"{where}.{f.name}" if where else f.name)
            kwargs[f.name] = value
        try:
            return cls(**kwargs)
        except ConfigError as exc:
            # a section met under another name (one soil of [soils]) names its own key, not the class's
            msg = str(exc)
            if where and cls.section and where != cls.section and msg.startswith(cls.section + "."):
                raise ConfigError(where + msg[len(cls.section):]) from None
            raise
        except TypeError as exc:  # a required field missing
            missing = [f.name for f in dataclasses.fields(cls)
                       if f.name not in kwargs and f.default is dataclasses.MISSING
                       and f.default_factory is dataclasses.MISSING]
            if missing:
                keys = ", ".join(f"{where}.{m}" if where else m for m in missing)
                raise ConfigError(f"missing required key(s): {keys}") from None
            raise ConfigError(str(exc)) from None

    def to_mapping(self) -> dict[str, Any]:
        """Plain dict (lists for tuples, nested dicts), omitting ``None`` values."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if v is None:
                continue
            if isinstance(v, Config):
                out[f.name] = v.to_mapping()
            elif isinstance(v, tuple):
                out[f.name] = [list(x) if isinstance(x, tuple) else x for x in v]
            else:
                out[f.name] = v
        return out

    def replace(self: T, **changes: Any) -> T:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def reject_unknown(mapping: Mapping[str, Any], allowed: Sequence[str], where: str) -> None:
    """Raise ``ConfigError`` for the first key of ``mapping`` not in ``allowed``."""
    for key in mapping:
        if key not in allowed:
            full = f"{where}.{key}" if where else str(key)
            close = difflib.get_close_matches(str(key), list(allowed), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ConfigError(f"unknown key {full!r}{hint} (allowed: {', '.join(allowed)})")


def sub_config(cls: type[Config], default_factory: Any = None, *, doc: str = "") -> Any:
    """A nested config section."""
    factory = default_factory if default_factory is not None else cls
    return dataclasses.field(default_factory=factory, metadata={"config": cls, "doc": doc})
