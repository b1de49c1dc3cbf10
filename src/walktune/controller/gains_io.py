"""Read and write the gain files (a `walktune.Gains`) as YAML (configs/gains/table2.yaml) through walktune.config.

YAML layout (mirrors Tables II/III; configs/gains/table2.yaml)::

    name: table2                      # optional
    description: ...                  # optional
    th_b: 87.5                        # deg, torso attraction angle
    states:                           # leg states 1-4 (Fig. 3), both legs
      1: {k_d1: 400, k_d2: 700, k_d3: 30, k_d4: 20, b_d1: 50, b_d2: 300, b_d3: 5, b_d4: 15, th_l: 68, th_a: 0}
      ...
      4: {..., k_d2: 0, b_d2: 0, th_l: null, ...}   # Table II's "-"

Gains in N m/rad and N m s/rad, angles in degrees (th_b, th_l absolute from
+x; th_a relative). k_d1 and b_d1 (torso) are written in every row as in
the tables and must be equal in all of them: the torso gains never switch.
Instead of `states:` a file may give `right: {states: ...}` and
`left: {states: ...}`, one table per leg. A top-level `provenance:` mapping
(where a tuned set came from) is accepted and kept apart from the gains.

Bad input is a one-line ConfigError naming the file, the field
(``states.2.k_d3``) and the value; an angle beyond 360 degrees either way is
an error, and one outside its physically meaningful range
(`leg_gains.ANGLE_RANGE_DEG`) loads with a logged warning naming the same.
"""
from __future__ import annotations

import logging
import math
import os
from collections.abc import Mapping
from typing import Any, cast

import numpy as np

from walktune.config import Fields, dump_yaml, load_yaml, show_value, write_text_atomic
from walktune.config.schema import Schema
from walktune.controller.gain_file_schema import ANGLE_HINT, GAIN_FILE, LEG_TABLE, STATE_ROW
from walktune.controller.gain_layout import LEG_KEYS, LEG_STATES, LEGS
from walktune.controller.leg_gains import FIELD_OF, LegStateGains, angle_range_problem, unset_thigh_problem
from walktune.errors import ConfigError

__all__ = [
    "gain_file_text",
    "read_gain_file",
    "gain_fields_from_dict",
    "gains_to_dict",
    "write_gains",
    "degrees_out",
    "ANGLE_HINT",
]

log = logging.getLogger(__name__)

_YAML_HEADER = (
    "# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):\n"
    "# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.\n"
)

def _angle(schema: Schema, fields: Fields, key: str) -> float | None:
    """An angle entry in degrees (a row of `schema`): an error beyond
    ANGLE_LIMIT_DEG, a warning outside its physically meaningful range."""
    value: float | None = schema.get(fields, key)
    if value is not None:
        problem = angle_range_problem(key, value)
        if problem:
            log.warning("%s: %s = %s: %s", fields.source, fields.path(key), show_value(fields.raw(key)), problem)
    return value


def _leg_rows(table: Fields, torso: dict[str, tuple[str, float]]) -> list[LegStateGains]:
    """The four LegStateGains of one `states:` table; the torso entries seen
    so far (k_d1, b_d1: (field, value)) must repeat in every row."""
    rows = _state_rows(table)
    legs = []
    for s in LEG_STATES:
        row = rows[s]
        STATE_ROW.check(row)
        values: dict[str, Any] = {}   # floats; th_l may be None (unset)
        for key in STATE_ROW.keys:
            values[key] = _angle(STATE_ROW, row, key) if key in ("th_l", "th_a") else STATE_ROW.get(row, key)
        for key in ("k_d1", "b_d1"):
            first = torso.setdefault(key, (row.path(key), values[key]))
            if values[key] != first[1]:
                raise row.error(
                    key,
                    f"the torso gains never switch, so {key} must be the same in every state"
                    f" ({first[0]} = {show_value(first[1])})",
                    row.raw(key),
                )
        if values["th_l"] is None:
            problem = unset_thigh_problem(values["k_d2"], values["b_d2"])
            if problem:
                raise row.error("th_l", problem, None)
        legs.append(LegStateGains(**{
            FIELD_OF[k]: math.radians(values[k]) if k in ("th_l", "th_a") and values[k] is not None else values[k]
            for k in LEG_KEYS
        }))
    return legs


def gain_fields_from_dict(d: Mapping[str, Any], *, source: str = "<dict>") -> dict[str, Any]:
    """The fields of a `Gains` (its keyword arguments) from a mapping in the
    YAML layout (module docstring); `Gains.from_dict` builds the gains.

    Errors are one-line ConfigErrors naming `source` and the field.
    """
    top = Fields(d, source)
    GAIN_FILE.check(top)
    GAIN_FILE.get(top, "provenance")
    per_leg = "right" in top or "left" in top
    if per_leg and "states" in top:
        raise top.error("states", "give either states: (one table for both legs) or right: and left:, not both")
    if per_leg:
        for side in LEGS:
            if side not in top:
                other = "left" if side == "right" else "right"
                raise top.error(side, f"missing; a file that gives {other}: must give {side}: too")
        tables = {}
        for side in LEGS:
            leg = GAIN_FILE.get(top, side)
            LEG_TABLE.check(leg)
            tables[side] = LEG_TABLE.get(leg, "states")
    else:
        if "states" not in top:
            raise top.error("states", "missing (required): the table of leg states 1-4")
        tables = {"right": GAIN_FILE.get(top, "states")}  # both legs

    torso: dict[str, tuple[str, float]] = {}
    legs = {side: _leg_rows(table, torso) for side, table in tables.items()}
    legs.setdefault("left", legs["right"])
    return dict(
        k_torso=torso["k_d1"][1],
        b_torso=torso["b_d1"][1],
        th_b=math.radians(cast(float, _angle(GAIN_FILE, top, "th_b"))),   # required: never None
        right=tuple(legs["right"]),
        left=tuple(legs["left"]),
        name=GAIN_FILE.get(top, "name"),
        description=GAIN_FILE.get(top, "description"),
    )


def read_gain_file(path: str | os.PathLike[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read a gain file; returns (the fields of its `Gains`, as
    `gain_fields_from_dict`, and its `provenance:` mapping or {});
    `Gains.load_with_provenance` builds the gains."""
    data = load_yaml(path)
    fields = gain_fields_from_dict(data, source=os.fspath(path))
    return fields, dict(data.get("provenance") or {})


def gains_to_dict(gains: Any) -> dict[str, Any]:
    """The YAML layout of a `Gains` as plain data: degrees, N m/rad, N m s/rad.

    One `states:` table when both legs agree, else `right:` / `left:`.
    Degrees are written so that reading them back gives the same radians.
    """
    out: dict[str, Any] = {}
    if gains.name:
        out["name"] = gains.name
    if gains.description:
        out["description"] = gains.description
    out["th_b"] = degrees_out(gains.th_b)

    def rows(legs: tuple[LegStateGains, ...]) -> dict[int, dict[str, Any]]:
        table = {}
        for s, g in zip(LEG_STATES, legs):
            row: dict[str, Any] = {"k_d1": _number_out(gains.k_torso)}
            row.update({k: _number_out(getattr(g, FIELD_OF[k])) for k in ("k_d2", "k_d3", "k_d4")})
            row["b_d1"] = _number_out(gains.b_torso)
            row.update({k: _number_out(getattr(g, FIELD_OF[k])) for k in ("b_d2", "b_d3", "b_d4")})
            row["th_l"] = None if g.th_l is None else degrees_out(g.th_l)
            row["th_a"] = degrees_out(g.th_a)
            table[s] = row
        return table

    if gains.symmetric:
        out["states"] = rows(gains.right)
    else:
        out["right"] = {"states": rows(gains.right)}
        out["left"] = {"states": rows(gains.left)}
    return out


def gain_file_text(gains: Any, *, provenance: Mapping[str, Any] | None = None, source: str = "<gains>") -> str:
    """The text of the gain file of a `Gains`: its header and YAML layout.

    provenance: optional mapping stored under a top-level `provenance:`
    (plain data; numpy scalars and arrays are converted); source: the file
    it is for, named in the error of a provenance that is not a mapping.
    """
    data = gains_to_dict(gains)
    if provenance is not None:
        if not isinstance(provenance, Mapping):
            raise ConfigError(f"{source}: provenance must be a mapping, got {type(provenance).__name__}")
        data["provenance"] = _plain(dict(provenance))
    return _YAML_HEADER + dump_yaml(data)


def write_gains(gains: Any, path: str | os.PathLike[str], *, provenance: Mapping[str, Any] | None = None) -> None:
    """Write a `Gains` to a gain file atomically (temporary file + os.replace):
    the text of `gain_file_text`."""
    write_text_atomic(path, gain_file_text(gains, provenance=provenance, source=os.fspath(path)))


def _state_rows(table: Fields) -> dict[int, Fields]:
    """The rows 1-4 of a `states:` mapping (keys 1..4, also accepted as "1".."4")."""
    rows: dict[int, Fields] = {}
    for key in table:
        s = key
        if isinstance(key, str) and key.strip() in ("1", "2", "3", "4"):
            s = int(key)
        if type(s) is not int or s not in LEG_STATES:
            raise table.error(key, "unknown key (allowed: the leg states 1, 2, 3, 4)")
        if s in rows:
            raise table.error(key, f"leg state {s} given twice")
        rows[s] = table.mapping(key)
    for s in LEG_STATES:
        if s not in rows:
            raise table.error(s, "missing (required): every leg state 1-4 needs a row")
    return rows


def _number_out(x: float) -> float | int:
    """A float for YAML, integral values as int (400 rather than 400.0)."""
    return int(x) if x.is_integer() and abs(x) < 2**53 else x


def degrees_out(rad: float) -> float | int:
    """rad in degrees, as the shortest decimal d with math.radians(d) == rad
    where one exists (so files read back to the same radians)."""
    d = math.degrees(rad)
    for digits in range(16):
        candidate = round(d, digits)
        if math.radians(candidate) == rad:
            return _number_out(candidate)
    up = down = d
    for _ in range(4):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        for candidate in (up, down):
            if math.radians(candidate) == rad:
                return candidate
    return d


def _plain(obj: Any) -> Any:
    """Plain YAML data from obj (numpy scalars/arrays, tuples, paths converted)."""
    if isinstance(obj, Mapping):
        return {str(k) if not isinstance(k, (str, int)) else k: _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if obj is None or isinstance(obj, (str, bool, int, float)):
        return obj
    return str(obj)
