"""A file format's fields as data: key, kind, unit, bounds, default, what it is.

Each walktune file format declares its schema once, as a `Schema` of `Field`
rows (the gain file: `walktune.controller.gain_file_schema`; the study file:
`walktune.tuning.study_schema`; the optimiser's space: `walktune.tuning.space`;
the speed-library file: `walktune.library.schema`; the robot profile, whose
fields are all numbers: `walktune.robot.schema`). The reader of the format
checks a mapping's keys against it (`Schema.check`: an unknown key is a
one-line error with "did you mean", a missing required key names it) and
reads each value through it (`Schema.get`), so the one-line errors come from
the declared rows:

- ``FILE: FIELD: unknown key (allowed: a, b, c); did you mean b?``
- ``FILE: FIELD: missing (required)``
- ``FILE: FIELD = VALUE: expected a number`` (text, a whole number >= LO,
  true or false, a list ..., or the row's own `expect`)
- ``FILE: FIELD = VALUE: must be >= LO (HINT)``, ``must be <= HI (HINT)``,
  ``must be > LO UNIT`` (a strict bound)

`markdown_table` renders a schema as the field table of the docs;
`render_tables` remakes the marked tables of a page (docs/file-formats.md,
kept equal to the schemas by tests/test_file_formats.py).
"""
from __future__ import annotations

import importlib
import math
import numbers
import re
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

from walktune.config.fields import Fields, field_path, one_of, show_value, to_number
from walktune.errors import ConfigError

__all__ = ["REQUIRED", "Field", "Kind", "Schema", "markdown_table", "render_tables"]


class _Required:
    """The default of a field that must be given."""

    def __repr__(self) -> str:
        return "REQUIRED"


#: The `default` of a required field.
REQUIRED: Any = _Required()


class Kind(StrEnum):
    """What a field holds."""

    NUMBER = "number"      #: a finite number (int or float; not a boolean, not text), read as a float
    WHOLE = "whole"        #: a whole number (an int, not a boolean)
    TEXT = "text"          #: text, optionally one of `choices`
    BOOL = "bool"          #: true or false
    MAPPING = "mapping"    #: a mapping of `key: value` lines (read as `Fields`)
    LIST = "list"          #: a list [a, b, ...]
    NUMBERS = "numbers"    #: a list of finite numbers, each within the bounds (read as a tuple of floats)
    ANY = "any"            #: checked by the reader (e.g. text or a mapping; `expect` says what, for the docs)


#: what the type error of a kind says it expected
_EXPECT = {
    Kind.WHOLE: "a whole number",
    Kind.TEXT: "text",
    Kind.BOOL: "true or false",
    Kind.MAPPING: "a mapping of `key: value` lines",
    Kind.LIST: "a list [a, b, ...]",
    Kind.NUMBERS: "a list [a, b, ...]",
}


@dataclass(frozen=True)
class Field:
    """One field of a file format.

    key: its name in the file; kind: what it holds (`Kind`); unit: of a
    number ('' when none); lo, hi: bounds of a number (None: unbounded),
    lo_strict / hi_strict: the bound itself is excluded; default: the value
    when absent (`REQUIRED`: it must be given); nullable: a YAML null is
    allowed and read as None; choices: the allowed texts (None: any);
    length: the number of items of a list (None: any);
    expect: what the error says is expected, for a value of the wrong type
    or out of bounds (instead of the kind's words and the bound); hint:
    appended to a bound's error in parentheses; doc: what the field is.
    """

    key: str
    kind: Kind
    unit: str = ""
    lo: float | None = None
    hi: float | None = None
    lo_strict: bool = False
    hi_strict: bool = False
    default: Any = None
    nullable: bool = False
    choices: tuple[str, ...] | None = None
    length: int | None = None
    expect: str = ""
    hint: str = ""
    doc: str = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def bounds_text(self) -> str:
        """The bounds as the docs show them: '>= 0', '(0, 1)', '[-30, 30]', '' when none."""
        if self.lo is not None and self.hi is not None:
            return (f"{'(' if self.lo_strict else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_strict else ']'}")
        if self.lo is not None:
            return f"{'>' if self.lo_strict else '>='} {self.lo:g}"
        if self.hi is not None:
            return f"{'<' if self.hi_strict else '<='} {self.hi:g}"
        return ""

    def read(self, fields: Fields, key: Any | None = None) -> Any:
        """The checked value of this field in `fields` (under `key`, default
        this field's key): the default when absent, else a one-line
        ConfigError naming the file, the field and the value."""
        key = self.key if key is None else key
        if key not in fields:
            if self.required:
                raise fields.error(key, "missing (required)")
            return self.default
        value = fields.raw(key)
        if value is None and self.nullable:
            return None
        if self.kind is Kind.NUMBER:
            return self._number(fields.source, fields.path(key), value)
        if self.kind is Kind.NUMBERS:
            items = fields.sequence(key, self.length)
            return tuple(self._number(fields.source, field_path(fields.path(key), i), v) for i, v in enumerate(items))
        if self.kind is Kind.WHOLE:
            if isinstance(value, bool) or not isinstance(value, int):
                bounds = f" {self.bounds_text()}" if self.bounds_text() else ""
                raise fields.error(key, f"expected {self.expect or 'a whole number' + bounds}", value)
            self._bounds(fields.source, fields.path(key), value, float(value))
            return value
        if self.kind is Kind.BOOL and not isinstance(value, bool):
            raise fields.error(key, f"expected {self.expect or _EXPECT[self.kind]}", value)
        if self.kind is Kind.TEXT:
            if not isinstance(value, str):
                raise fields.error(key, f"expected {self.expect or _EXPECT[self.kind]}", value)
            if self.choices is not None and value not in self.choices:
                raise fields.error(key, one_of(self.choices, value), value)
        if self.kind is Kind.MAPPING:
            if not isinstance(value, Mapping):
                raise fields.error(key, f"expected {self.expect or _EXPECT[self.kind]}", value)
            return Fields(value, fields.source, fields.path(key))
        if self.kind is Kind.LIST:
            if not isinstance(value, list):
                raise fields.error(key, f"expected {self.expect or _EXPECT[self.kind]}", value)
            return fields.sequence(key, self.length)
        return value

    def _number(self, source: str, path: str, value: Any) -> float:
        """A number at the field path `path` of file `source`."""
        if self.expect and (isinstance(value, bool) or not isinstance(value, numbers.Real)
                            or not math.isfinite(value)):
            raise ConfigError(f"{source}: {path} = {show_value(value)}: expected {self.expect}")
        x = to_number(value, source=source, field=path)
        self._bounds(source, path, value, x)
        return x

    def _bounds(self, source: str, path: str, value: Any, x: float) -> None:
        low = self.lo is not None and (x < self.lo or (self.lo_strict and x == self.lo))
        high = self.hi is not None and (x > self.hi or (self.hi_strict and x == self.hi))
        if not (low or high):
            return
        if self.expect:
            raise ConfigError(f"{source}: {path} = {show_value(value)}: expected {self.expect}")
        # a strict bound is shown with its unit (`must be > 0 s`), a closed one with the hint
        unit = f" {self.unit}" if self.unit and self.unit != "1" else ""
        hint = f" ({self.hint})" if self.hint else ""
        if low:
            bound = f"> {self.lo:g}{unit}" if self.lo_strict else f">= {self.lo:g}{hint}"
        else:
            bound = f"< {self.hi:g}{unit}" if self.hi_strict else f"<= {self.hi:g}{hint}"
        raise ConfigError(f"{source}: {path} = {show_value(value)}: must be {bound}")


@dataclass(frozen=True)
class Schema:
    """The fields of one mapping of a file format, in the order the docs list them.

    name: what the mapping is ('study file', 'scenario', ...), for the docs.
    """

    name: str
    fields: tuple[Field, ...]
    _by_key: dict[str, Field] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_key = {f.key: f for f in self.fields}
        if len(by_key) != len(self.fields):
            raise ValueError(f"Schema {self.name}: a key is declared twice")
        object.__setattr__(self, "_by_key", by_key)

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(f.key for f in self.fields)

    @property
    def required(self) -> tuple[str, ...]:
        return tuple(f.key for f in self.fields if f.required)

    def __getitem__(self, key: str) -> Field:
        return self._by_key[key]

    def default(self, key: str) -> Any:
        """The declared default of `key`."""
        return self._by_key[key].default

    def check(self, fields: Fields, *, required: Collection[str] | None = None) -> None:
        """Reject keys of `fields` that the schema does not declare (with "did
        you mean") and missing required ones (`required`: instead of the
        declared required keys)."""
        fields.check_keys(self.keys, required=self.required if required is None else tuple(required))

    def get(self, fields: Fields, key: str, **override: Any) -> Any:
        """The checked value of `key` in `fields` (`Field.read`); `override`:
        field attributes known only when reading (choices from the packaged
        initial states, a bound from another field), e.g. ``choices=names``."""
        row = self._by_key[key]
        return (replace(row, **override) if override else row).read(fields)

    def read(self, fields: Fields, *keys: str) -> dict[str, Any]:
        """{key: checked value} of `keys` (default: every field), after `check`."""
        self.check(fields)
        return {k: self.get(fields, k) for k in (keys or self.keys)}


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def markdown_table(schema: Schema) -> str:
    """The docs' table of `schema`: field, type, unit, bounds, default, meaning."""
    lines = ["| field | type | unit | bounds | default | meaning |", "| --- | --- | --- | --- | --- | --- |"]
    for f in schema.fields:
        kind = " | ".join(f.choices) if f.choices is not None else (
            f.expect if f.kind is Kind.ANY and f.expect else str(f.kind))
        default = "required" if f.required else ("" if f.default is None and not f.nullable
                                                 else show_value(f.default))
        if f.nullable:
            kind += " or null"
        lines.append(f"| `{f.key}` | {_cell(kind)} | {_cell(f.unit)} | {_cell(f.bounds_text())} | {_cell(default)}"
                     f" | {_cell(f.doc)} |")
    return "\n".join(lines) + "\n"


#: A docs page's generated table: `<!-- schema MODULE:NAME -->`, the table, `<!-- /schema -->`.
_TABLE = re.compile(r"(<!-- schema (?P<module>[\w.]+):(?P<name>\w+) -->\n)(?P<table>.*?)(<!-- /schema -->)", re.S)


def render_tables(text: str) -> str:
    """`text` (a docs page) with every marked table made again from its schema
    (`markdown_table` of MODULE.NAME); the page is up to date when this
    returns it unchanged."""
    def table(match: re.Match[str]) -> str:
        schema = getattr(importlib.import_module(match["module"]), match["name"])
        return f"{match[1]}{markdown_table(schema)}{match[5]}"

    return _TABLE.sub(table, text)
