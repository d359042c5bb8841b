"""Typed node properties: small converters with one job each (the click ParamType model).

A node class declares ``props = (Prop("maxLoop", Int(), default=-1, doc=...), ...)``; the loader
converts each JSON value with it and reports a pointer and the expected type when it cannot.
Numeric strings are accepted where numbers are expected, because the editor and behavior3js's
comparisons accept them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from b3py.base.errors import short_json


class Converter:
    """Turns a JSON value into the value the node uses, or raises ``ValueError(expected ...)``."""

    name = "any"

    def convert(self, value: Any) -> Any:
        return value

    def describe(self) -> str:
        return self.name

    def fail(self, value: Any, extra: str = "") -> None:
        raise ValueError(f"expected {self.describe()}{extra}, got {short_json(value)}")


def _number(value: Any) -> float | int | None:
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return value
    if isinstance(value, str) and value.strip():
        try:
            return float(value) if any(c in value for c in ".eEn") else int(value, 10)
        except ValueError:
            try:
                return float(value)
            except ValueError:
                return None
    return None


class Int(Converter):
    name = "an integer"

    def convert(self, value: Any) -> int:
        n = _number(value)
        if n is None or (isinstance(n, float) and (not math.isfinite(n) or n != int(n))):
            self.fail(value)
        return int(n)  # type: ignore[arg-type]


class Number(Converter):
    name = "a number"

    def convert(self, value: Any) -> float | int:
        n = _number(value)
        if n is None or (isinstance(n, float) and not math.isfinite(n)):
            self.fail(value)
        return n  # type: ignore[return-value]


class String(Converter):
    name = "a string"

    def convert(self, value: Any) -> str:
        if isinstance(value, str):
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return str(value)  # the editor turns "007" into 7; give it back as text
        self.fail(value)
        raise AssertionError


class Boolean(Converter):
    name = "true or false"

    def convert(self, value: Any) -> bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.strip().lower() in ("true", "false"):
            return value.strip().lower() == "true"  # the editor keeps typed "true" as a string
        if value in (0, 1) and not isinstance(value, float):
            return bool(value)
        self.fail(value)
        raise AssertionError


class Choice(Converter):
    def __init__(self, *choices: str):
        self.choices = choices

    def describe(self) -> str:
        return "one of " + ", ".join(repr(c) for c in self.choices)

    def convert(self, value: Any) -> str:
        if value not in self.choices:
            self.fail(value)
        return value


class Names(Converter):
    """A list of names: a JSON list of strings, or one string separated by commas (editor-friendly)."""

    name = "a list of names (JSON list or comma-separated string)"

    def __init__(self, min_items: int = 0):
        self.min_items = min_items

    def convert(self, value: Any) -> tuple[str, ...]:
        if isinstance(value, str):
            items = [s.strip() for s in value.split(",") if s.strip()]
        elif isinstance(value, list) and all(isinstance(v, (str, int)) and not isinstance(v, bool)
                                             for v in value):
            items = [str(v) for v in value]
        else:
            self.fail(value)
            raise AssertionError
        if len(items) < self.min_items:
            self.fail(value, f" with at least {self.min_items} item(s)")
        if len(set(items)) != len(items):
            self.fail(value, " without repeats")
        return tuple(items)


class Json(Converter):
    name = "any JSON value"


class Prop:
    """A declared node property: its JSON key, converter, default and allowed range."""

    __slots__ = ("key", "type", "default", "doc", "min", "max", "min_exclusive")

    def __init__(self, key: str, type: Converter | None = None, default: Any = None, doc: str = "",
                 *, min: float | None = None, max: float | None = None,
                 min_exclusive: bool = False):
        self.key = key
        self.type = type or Json()
        self.default = default
        self.doc = doc
        self.min = min
        self.max = max
        self.min_exclusive = min_exclusive

    def convert(self, value: Any) -> Any:
        v = self.type.convert(value)
        if self.min is not None and (v < self.min or (self.min_exclusive and v == self.min)):
            op = ">" if self.min_exclusive else "≥"
            raise ValueError(f"must be {op} {self.min}, got {short_json(value)}")
        if self.max is not None and v > self.max:
            raise ValueError(f"must be ≤ {self.max}, got {short_json(value)}")
        return v

    def describe(self) -> str:
        rng = ""
        if self.min is not None:
            rng += f", {'>' if self.min_exclusive else '≥'} {self.min}"
        if self.max is not None:
            rng += f", ≤ {self.max}"
        return f"{self.type.describe()}{rng}"


def props_by_key(props: Sequence[Prop]) -> dict[str, Prop]:
    return {p.key: p for p in props}
