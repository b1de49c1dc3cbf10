"""Checked reading of values from a loaded YAML mapping.

Every error is a one-line ConfigError of the form
``FILE: FIELD = VALUE: PROBLEM`` (or ``FILE: FIELD: PROBLEM``), where FIELD is
the dotted path of the field in the file, e.g.
``configs/gains/x.yaml: states.1.k_d2 = 'abc': expected a number``.

`Fields` wraps one mapping together with its file name and field path; the
free functions `check_keys` and `to_number` do the same checks for callers
that hold a bare value.
"""
from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Collection, Iterable, Mapping
from typing import Any, Literal, overload

from walktune.errors import ConfigError

__all__ = ["Fields", "check_keys", "finite_or_none", "to_number", "field_path", "show_value", "NONNEGATIVE_HINT",
           "one_of", "did_you_mean"]

_MISSING: Any = object()

#: Hint appended when a stiffness or damping is negative.
NONNEGATIVE_HINT = "stiffness and damping cannot be negative"


def field_path(where: str, key: Any) -> str:
    """The dotted field path of `key` inside the field `where` ('' = top level)."""
    return f"{where}.{key}" if where else str(key)


def show_value(value: Any, limit: int = 60) -> str:
    """A short YAML-like rendering of a value for an error message."""
    if value is None:
        text = "null"
    elif isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, numbers.Integral):
        text = str(int(value))
    elif isinstance(value, numbers.Real):
        text = repr(float(value))
    else:
        text = repr(value)
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _where(source: str, field: str, value: Any = _MISSING) -> str:
    if value is _MISSING:
        return f"{source}: {field}"
    return f"{source}: {field} = {show_value(value)}"


def check_keys(
    mapping: Mapping,
    allowed: Iterable,
    *,
    source: str,
    where: str = "",
    required: Iterable = (),
) -> None:
    """Reject keys of `mapping` outside `allowed`, and missing `required` keys.

    The error names the file, the field path of the bad key and the allowed
    keys (with a "did you mean" when one is close).
    """
    allowed = list(allowed)
    allowed_set = set(allowed)
    for key in mapping:
        if isinstance(key, bool) or key not in allowed_set:
            names = [str(a) for a in allowed]
            raise ConfigError(
                f"{source}: {field_path(where, key)}: unknown key (allowed: {', '.join(names)})"
                + did_you_mean(key, names)
            )
    for key in required:
        if key not in mapping:
            raise ConfigError(f"{source}: {field_path(where, key)}: missing (required)")


def did_you_mean(value: Any, names: Iterable[Any]) -> str:
    """"; did you mean NAME?" for the name of `names` closest to `value` (difflib; `check_keys`,
    `one_of` and the other unknown-name errors end with it), or "" when none is close: the tail of a one-line error on an unknown name."""
    close = difflib.get_close_matches(str(value), [str(n) for n in names], n=1)
    return f"; did you mean {close[0]}?" if close else ""


def one_of(choices: Collection[str], value: Any) -> str:
    """The problem of a text outside `choices`: "expected one of a, b" (with a "did you mean" when one is
    close, as `check_keys` says of keys)."""
    return f"expected one of {', '.join(choices)}" + did_you_mean(value, choices)


def finite_or_none(x: Any) -> float | None:
    """x as a float when it is a finite number, else None (NaN, inf, None,
    text): the lenient reading of results and metrics for JSON and scores,
    never of input (input goes through `to_number`, which names the field)."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def to_number(
    value: Any,
    *,
    source: str,
    field: str,
    min: float | None = None,
    max: float | None = None,
    hint: str = "",
) -> float:
    """`value` as a finite float within [min, max], or a ConfigError naming `field`.

    Accepts int and float (and numpy scalars); rejects booleans, strings
    (even "700"), null, NaN and infinities.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        if isinstance(value, str):
            try:
                text_number = float(value)
            except ValueError:
                problem = "expected a number"
            else:  # '700' quoted: a number as text; 'nan', 'inf' (YAML's are .nan, .inf): never a finite one
                problem = ("expected a number, got text (write it without quotes)" if math.isfinite(text_number)
                           else "expected a finite number")
        elif isinstance(value, bool):
            problem = "expected a number, got a boolean"
        elif value is None:
            problem = "expected a number, got nothing"
        else:
            problem = "expected a number"
        raise ConfigError(f"{_where(source, field, value)}: {problem}")
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(f"{_where(source, field, value)}: expected a finite number")
    suffix = f" ({hint})" if hint else ""
    if min is not None and x < min:
        raise ConfigError(f"{_where(source, field, value)}: must be >= {min:g}{suffix}")
    if max is not None and x > max:
        raise ConfigError(f"{_where(source, field, value)}: must be <= {max:g}{suffix}")
    return x


class Fields:
    """A mapping from a YAML file, with the file name and its field path.

    data: the mapping; source: the file name as the user gave it; where: the
    dotted path of this mapping in the file ('' for the top level).
    """

    def __init__(self, data: Mapping, source: str, where: str = "") -> None:
        if not isinstance(data, Mapping):
            raise ConfigError(f"{_where(source, where or '<top>', data)}: expected a mapping of `key: value` lines")
        self.data = data
        self.source = source
        self.where = where

    def __contains__(self, key: Any) -> bool:
        return key in self.data

    def __iter__(self):
        return iter(self.data)

    def path(self, key: Any) -> str:
        """Dotted field path of `key`."""
        return field_path(self.where, key)

    def error(self, key: Any, problem: str, value: Any = _MISSING) -> ConfigError:
        """A ConfigError about the field `key` (with its value when given)."""
        return ConfigError(f"{_where(self.source, self.path(key), value)}: {problem}")

    def check_keys(self, allowed: Iterable, required: Iterable = ()) -> None:
        """See `check_keys`."""
        check_keys(self.data, allowed, source=self.source, where=self.where, required=required)

    def raw(self, key: Any, default: Any = _MISSING) -> Any:
        """The value as loaded; missing and no default -> ConfigError."""
        if key in self.data:
            return self.data[key]
        if default is _MISSING:
            raise ConfigError(f"{self.source}: {self.path(key)}: missing (required)")
        return default

    @overload
    def number(
        self, key: Any, *, min: float | None = ..., max: float | None = ..., hint: str = ...,
        default: float = ..., allow_none: Literal[False] = ...,
    ) -> float: ...

    @overload
    def number(
        self, key: Any, *, min: float | None = ..., max: float | None = ..., hint: str = ...,
        default: Any = ..., allow_none: bool = ...,
    ) -> float | None: ...

    def number(
        self,
        key: Any,
        *,
        min: float | None = None,
        max: float | None = None,
        hint: str = "",
        default: Any = _MISSING,
        allow_none: bool = False,
    ) -> float | None:
        """A finite number (float); see `to_number`.

        allow_none: a YAML null is returned as None. default: returned when
        the key is absent (otherwise the key is required).
        """
        if key not in self.data and default is not _MISSING:
            return default
        value = self.raw(key)
        if value is None and allow_none:
            return None
        return to_number(value, source=self.source, field=self.path(key), min=min, max=max, hint=hint)

    def whole(self, key: Any, *, min: int = 1, default: Any = _MISSING) -> Any:
        """A whole number (int, not bool) >= min: "expected a whole number >=
        MIN" otherwise. default: returned as it is when the key is absent
        (otherwise the key is required)."""
        if key not in self.data and default is not _MISSING:
            return default
        value = self.raw(key)
        if isinstance(value, bool) or not isinstance(value, int) or value < min:
            raise self.error(key, f"expected a whole number >= {min}", value)
        return value

    def string(self, key: Any, default: Any = _MISSING, choices: Collection[str] | None = None) -> str:
        """A string (optionally one of `choices`)."""
        if key not in self.data and default is not _MISSING:
            return default
        value = self.raw(key)
        if not isinstance(value, str):
            raise self.error(key, "expected text", value)
        if choices is not None and value not in choices:
            raise self.error(key, one_of(choices, value), value)
        return value

    def mapping(self, key: Any, default: Any = _MISSING) -> Fields:
        """The sub-mapping at `key`, as Fields."""
        if key not in self.data and default is not _MISSING:
            return default
        value = self.raw(key)
        if not isinstance(value, Mapping):
            raise self.error(key, "expected a mapping of `key: value` lines", value)
        return Fields(value, self.source, self.path(key))

    def sequence(self, key: Any, length: int | None = None, default: Any = _MISSING) -> list:
        """A list (optionally of exactly `length` items)."""
        if key not in self.data and default is not _MISSING:
            return default
        value = self.raw(key)
        if not isinstance(value, list):
            raise self.error(key, "expected a list [a, b, ...]", value)
        if length is not None and len(value) != length:
            raise self.error(key, f"expected a list of {length} items, got {len(value)}", value)
        return value

    def numbers(
        self, key: Any, length: int | None = None, *, min: float | None = None, max: float | None = None,
        default: Any = _MISSING,
    ) -> tuple[float, ...]:
        """A list of finite numbers, as a tuple of floats; items are named KEY.I."""
        if key not in self.data and default is not _MISSING:
            return default
        items = self.sequence(key, length)
        where = self.path(key)
        return tuple(
            to_number(v, source=self.source, field=field_path(where, i), min=min, max=max)
            for i, v in enumerate(items)
        )

    def strings(self, key: Any, choices: Collection[str] | None = None, default: Any = _MISSING) -> tuple[str, ...]:
        """A list of strings (optionally each one of `choices`, no repeats)."""
        if key not in self.data and default is not _MISSING:
            return default
        items = self.sequence(key)
        where = self.path(key)
        out: list[str] = []
        for i, v in enumerate(items):
            if not isinstance(v, str):
                raise ConfigError(f"{_where(self.source, field_path(where, i), v)}: expected text")
            if choices is not None and v not in choices:
                raise ConfigError(f"{_where(self.source, field_path(where, i), v)}: {one_of(choices, v)}")
            if v in out:
                raise ConfigError(f"{_where(self.source, field_path(where, i), v)}: given twice")
            out.append(v)
        return tuple(out)
