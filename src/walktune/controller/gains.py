"""Controller gains: the spring-damper parameters of Tables II and III.

Units inside walktune are SI with radians: stiffness k in N m/rad, damping b
in N m s/rad, attraction angles in rad (absolute from the world +x axis,
model.md). The paper writes k "in N m" and angles in degrees; the YAML files
keep the paper's numbers, so angles are given in degrees there (and in the
flat `get` / `with_values` interface used by the tuning studies).

YAML layout (mirrors the tables; configs/gains/table2.yaml)::

    name: table2                      # optional
    description: ...                  # optional
    th_b: 87.5                        # deg, torso attraction angle
    states:                           # leg states 1-4 (Fig. 3), both legs
      1: {k_d1: 400, k_d2: 700, k_d3: 30, k_d4: 20, b_d1: 50, b_d2: 300, b_d3: 5, b_d4: 15, th_l: 68, th_a: 0}
      ...
      4: {..., k_d2: 0, b_d2: 0, th_l: null, ...}   # Table II's "-"

k_d1 and b_d1 (torso) are written in every row as in the tables and must be
equal in all of them: the torso gains never switch. Instead of `states:` a
file may give `right: {states: ...}` and `left: {states: ...}`, one table per
leg. A top-level `provenance:` mapping (where a tuned set came from) is
accepted and kept apart from the gains (`Gains.load_with_provenance`).
"""
from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from walktune.config import NONNEGATIVE_HINT, Fields, dump_yaml, load_yaml, show_value, to_number, write_text_atomic
from walktune.errors import ConfigError

__all__ = ["Gains", "LegStateGains", "LEG_STATES", "LEG_KEYS", "LEGS"]

#: The four leg states of Fig. 3 (1 stance, 2 heel off, 3 swing, 4 knee extended).
LEG_STATES = (1, 2, 3, 4)
#: The legs, in the order of `Gains.vector`.
LEGS = ("right", "left")
#: Per-leg table columns (paper names), in the order of `Gains.vector`.
LEG_KEYS = ("k_d2", "k_d3", "k_d4", "b_d2", "b_d3", "b_d4", "th_l", "th_a")
#: The LegStateGains field of each paper column.
_FIELD_OF = dict(zip(LEG_KEYS, ("k_hip", "k_knee", "k_ankle", "b_hip", "b_knee", "b_ankle", "th_l", "th_a")))
_ANGLES = ("th_l", "th_a")
_ROW_KEYS = ("k_d1", "k_d2", "k_d3", "k_d4", "b_d1", "b_d2", "b_d3", "b_d4", "th_l", "th_a")
_TOP_KEYS = ("name", "description", "th_b", "states", "right", "left", "provenance")
_NAME_RE = re.compile(r"^(?:(right|left)\.)?(" + "|".join(LEG_KEYS) + r")@([1-4])$")
_NAME_HELP = (
    "names are th_b, k_d1, b_d1, KEY@STATE (both legs) or right.KEY@STATE / left.KEY@STATE,"
    f" with KEY one of {', '.join(LEG_KEYS)} and STATE 1-4"
)
_YAML_HEADER = (
    "# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):\n"
    "# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.\n"
)


def _check_value(owner: str, name: str, value: Any, nonnegative: bool) -> float:
    return to_number(
        value,
        source=owner,
        field=name,
        min=0.0 if nonnegative else None,
        hint=NONNEGATIVE_HINT if nonnegative else "",
    )


@dataclass(frozen=True)
class LegStateGains:
    """Gains of one leg in one leg state (one row of Table II / III).

    k_hip (k_d2): thigh spring on th1 / th4 (inertial frame), N m/rad;
    k_knee (k_d3), k_ankle (k_d4): springs on the relative knee and ankle
    angles, N m/rad; b_hip (b_d2), b_knee (b_d3), b_ankle (b_d4): dampers,
    N m s/rad; th_l: thigh attraction angle, rad, absolute from +x (None only
    where k_hip = b_hip = 0, Table II's "-"); th_a: ankle attraction angle
    (relative ankle angle, 0 = foot perpendicular to shank), rad.
    """

    k_hip: float
    k_knee: float
    k_ankle: float
    b_hip: float
    b_knee: float
    b_ankle: float
    th_l: float | None
    th_a: float

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for name in ("k_hip", "k_knee", "k_ankle", "b_hip", "b_knee", "b_ankle"):
            object.__setattr__(self, name, _check_value(owner, name, getattr(self, name), nonnegative=True))
        object.__setattr__(self, "th_a", _check_value(owner, "th_a", self.th_a, nonnegative=False))
        if self.th_l is None:
            if self.k_hip != 0.0 or self.b_hip != 0.0:
                raise ConfigError(
                    f"{owner}: th_l = None is allowed only where k_hip = b_hip = 0"
                    f" (got k_hip = {self.k_hip:g}, b_hip = {self.b_hip:g})"
                )
        else:
            object.__setattr__(self, "th_l", _check_value(owner, "th_l", self.th_l, nonnegative=False))

    def as_tuple(self) -> tuple[float, ...]:
        """(k_d2, k_d3, k_d4, b_d2, b_d3, b_d4, th_l, th_a), SI and rad; th_l None -> 0.0."""
        return tuple(
            0.0 if getattr(self, _FIELD_OF[k]) is None else getattr(self, _FIELD_OF[k]) for k in LEG_KEYS
        )


def _legs_tuple(owner: str, side: str, value: Any) -> tuple[LegStateGains, ...]:
    legs = tuple(value)
    if len(legs) != 4 or not all(isinstance(g, LegStateGains) for g in legs):
        raise ConfigError(f"{owner}: {side} must be 4 LegStateGains, one per leg state 1-4")
    return legs


@dataclass(frozen=True)
class Gains:
    """A full gain set of the controller, eqs. (16)-(17) with Tables II-III.

    k_torso (k_d1): torso spring on th, N m/rad; b_torso (b_d1): N m s/rad;
    th_b: torso attraction angle, rad (upright pi/2); these never switch.
    right, left: 4 LegStateGains each, for leg states 1-4.
    name, description: labels; they do not take part in equality.
    """

    k_torso: float
    b_torso: float
    th_b: float
    right: tuple[LegStateGains, ...]
    left: tuple[LegStateGains, ...]
    name: str = field(default="", compare=False)
    description: str = field(default="", compare=False)
    _table: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for name in ("k_torso", "b_torso"):
            object.__setattr__(self, name, _check_value(owner, name, getattr(self, name), nonnegative=True))
        object.__setattr__(self, "th_b", _check_value(owner, "th_b", self.th_b, nonnegative=False))
        object.__setattr__(self, "right", _legs_tuple(owner, "right", self.right))
        object.__setattr__(self, "left", _legs_tuple(owner, "left", self.left))
        table = np.array([[g.as_tuple() for g in self.right], [g.as_tuple() for g in self.left]], dtype=float)
        table.setflags(write=False)
        object.__setattr__(self, "_table", table)

    # ---- numeric views -------------------------------------------------

    def vector(self, state_r: int, state_l: int) -> np.ndarray:
        """Gain vector g (19,) for the legs' current states (the layout of
        `walktune.controller.feedback`).

        [k_d1, b_d1, th_b, then the right leg's (k_d2, k_d3, k_d4, b_d2,
        b_d3, b_d4, th_l, th_a) in state_r, then the left leg's in state_l];
        N m/rad, N m s/rad, rad; an unset th_l (state 4's "-") is 0.0, where
        its spring and damper are zero anyway. state_r, state_l: 1-4.
        """
        if state_r not in LEG_STATES or state_l not in LEG_STATES:
            raise ValueError(f"Gains.vector: leg states must be 1-4, got ({state_r!r}, {state_l!r})")
        return np.concatenate(
            ((self.k_torso, self.b_torso, self.th_b), self._table[0, int(state_r) - 1], self._table[1, int(state_l) - 1])
        )

    def leg_table(self) -> np.ndarray:
        """All per-leg gains (2, 4, 8): [leg (right, left), state 1-4, column
        in `vector`'s order], SI and rad, unset th_l as 0.0 (a copy)."""
        return self._table.copy()

    def leg(self, side: str) -> tuple[LegStateGains, ...]:
        """The four LegStateGains of 'right' or 'left'."""
        if side not in LEGS:
            raise ValueError(f"Gains.leg: side must be 'right' or 'left', got {side!r}")
        return self.right if side == "right" else self.left

    @property
    def symmetric(self) -> bool:
        """True when both legs use the same table."""
        return self.right == self.left

    # ---- YAML ----------------------------------------------------------

    @classmethod
    def from_dict(cls, d: Mapping, source: str = "<dict>") -> Gains:
        """Build from a mapping in the YAML layout (module docstring).

        Angles in degrees, gains in N m/rad and N m s/rad. Errors are
        one-line ConfigErrors naming `source` and the field
        (``states.2.k_d3``).
        """
        top = Fields(d, source)
        top.check_keys(_TOP_KEYS, required=("th_b",))
        if "provenance" in top:
            top.mapping("provenance")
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
                leg = top.mapping(side)
                leg.check_keys(("states",), required=("states",))
                tables[side] = leg.mapping("states")
        else:
            if "states" not in top:
                raise top.error("states", "missing (required): the table of leg states 1-4")
            tables = {"right": top.mapping("states")}  # both legs

        torso: dict[str, tuple[str, float]] = {}
        legs: dict[str, list[LegStateGains]] = {}
        for side, table in tables.items():
            rows = _state_rows(table)
            legs[side] = []
            for s in LEG_STATES:
                row = rows[s]
                row.check_keys(_ROW_KEYS, required=_ROW_KEYS)
                values = {}
                for key in _ROW_KEYS:
                    if key in _ANGLES:
                        values[key] = row.number(key, allow_none=(key == "th_l"))
                    else:
                        values[key] = row.number(key, min=0.0, hint=NONNEGATIVE_HINT)
                for key in ("k_d1", "b_d1"):
                    first = torso.setdefault(key, (row.path(key), values[key]))
                    if values[key] != first[1]:
                        raise row.error(
                            key,
                            f"the torso gains never switch, so {key} must be the same in every state"
                            f" ({first[0]} = {show_value(first[1])})",
                            row.raw(key),
                        )
                if values["th_l"] is None and (values["k_d2"] != 0.0 or values["b_d2"] != 0.0):
                    raise row.error(
                        "th_l",
                        "allowed only where k_d2 = b_d2 = 0 (Table II's '-');"
                        f" here k_d2 = {values['k_d2']:g}, b_d2 = {values['b_d2']:g}",
                        None,
                    )
                legs[side].append(
                    LegStateGains(
                        **{
                            _FIELD_OF[k]: (
                                math.radians(values[k]) if k in _ANGLES and values[k] is not None else values[k]
                            )
                            for k in LEG_KEYS
                        }
                    )
                )
        legs.setdefault("left", legs["right"])
        return cls(
            k_torso=torso["k_d1"][1],
            b_torso=torso["b_d1"][1],
            th_b=math.radians(top.number("th_b")),
            right=tuple(legs["right"]),
            left=tuple(legs["left"]),
            name=top.string("name", default=""),
            description=top.string("description", default=""),
        )

    @classmethod
    def from_yaml(cls, path: str | os.PathLike) -> Gains:
        """Load a gain file (any `provenance:` in it is ignored)."""
        return cls.load_with_provenance(path)[0]

    @classmethod
    def load_with_provenance(cls, path: str | os.PathLike) -> tuple[Gains, dict]:
        """Load a gain file; returns (gains, its `provenance:` mapping or {})."""
        data = load_yaml(path)
        gains = cls.from_dict(data, source=os.fspath(path))
        return gains, dict(data.get("provenance") or {})

    def to_dict(self) -> dict:
        """The YAML layout as plain data: degrees, N m/rad, N m s/rad.

        One `states:` table when both legs agree, else `right:` / `left:`.
        Degrees are written so that reading them back gives the same radians.
        """
        out: dict[str, Any] = {}
        if self.name:
            out["name"] = self.name
        if self.description:
            out["description"] = self.description
        out["th_b"] = _degrees_out(self.th_b)

        def rows(legs: tuple[LegStateGains, ...]) -> dict:
            table = {}
            for s, g in zip(LEG_STATES, legs):
                row: dict[str, Any] = {"k_d1": _number_out(self.k_torso)}
                row.update({k: _number_out(getattr(g, _FIELD_OF[k])) for k in ("k_d2", "k_d3", "k_d4")})
                row["b_d1"] = _number_out(self.b_torso)
                row.update({k: _number_out(getattr(g, _FIELD_OF[k])) for k in ("b_d2", "b_d3", "b_d4")})
                row["th_l"] = None if g.th_l is None else _degrees_out(g.th_l)
                row["th_a"] = _degrees_out(g.th_a)
                table[s] = row
            return table

        if self.symmetric:
            out["states"] = rows(self.right)
        else:
            out["right"] = {"states": rows(self.right)}
            out["left"] = {"states": rows(self.left)}
        return out

    def to_yaml(self, path: str | os.PathLike, provenance: Mapping | None = None) -> None:
        """Write the gain file atomically (temporary file + os.replace).

        provenance: optional mapping stored under a top-level `provenance:`
        (plain data; numpy scalars and arrays are converted).
        """
        data = self.to_dict()
        if provenance is not None:
            if not isinstance(provenance, Mapping):
                raise ConfigError(f"{os.fspath(path)}: provenance must be a mapping, got {type(provenance).__name__}")
            data["provenance"] = _plain(dict(provenance))
        write_text_atomic(path, _YAML_HEADER + dump_yaml(data))

    # ---- flat names for tuning -----------------------------------------

    def names(self, per_leg: bool = False) -> list[str]:
        """The tunable scalars' flat names.

        'th_b', 'k_d1', 'b_d1', then per state 1-4 the columns of LEG_KEYS as
        'k_d2@1' ... 'th_a@4' (both legs tied), or, with per_leg=True,
        'right.k_d2@1' ... 'left.th_a@4'. An unset th_l (state 4's "-") is
        left out.
        """
        out = ["th_b", "k_d1", "b_d1"]
        groups = [(f"{side}.", (side,)) for side in LEGS] if per_leg else [("", LEGS)]
        for prefix, sides in groups:
            for s in LEG_STATES:
                for key in LEG_KEYS:
                    if key == "th_l" and any(self.leg(side)[s - 1].th_l is None for side in sides):
                        continue
                    out.append(f"{prefix}{key}@{s}")
        return out

    def get(self, name: str) -> float:
        """The value of a flat name (see `names`); angles in DEGREES.

        The flat interface uses degrees because the studies and the gain
        files are written in degrees; gains in N m/rad, N m s/rad. A tied
        name whose legs differ, or an unset th_l, raises ConfigError.
        """
        if name == "th_b":
            return _degrees_out(self.th_b)
        if name in ("k_d1", "b_d1"):
            return self.k_torso if name == "k_d1" else self.b_torso
        sides, key, s = _parse_name(name, "Gains.get")
        values = [getattr(self.leg(side)[s - 1], _FIELD_OF[key]) for side in sides]
        if any(v is None for v in values):
            raise ConfigError(f"Gains.get: {name} is not set in this gain set (Table II's '-', where k_d2 = b_d2 = 0)")
        if len(set(values)) > 1:
            raise ConfigError(
                f"Gains.get: {name} differs between the legs ({', '.join(f'{sd} {v:g}' for sd, v in zip(sides, values))});"
                f" ask for right.{name} or left.{name}"
            )
        return _degrees_out(values[0]) if key in _ANGLES else values[0]

    def with_values(self, values: Mapping[str, float | None], source: str = "with_values") -> Gains:
        """A new Gains with the flat names in `values` set (angles in DEGREES).

        Tied names ('k_d2@1') set both legs, 'right.'/'left.' names one leg;
        giving both for the same entry is an error. th_l may be set to None
        only where k_d2 = b_d2 = 0 in the result. Unknown names, bad numbers
        and negative gains raise a one-line ConfigError naming the entry.
        """
        torso = {"th_b": self.th_b, "k_d1": self.k_torso, "b_d1": self.b_torso}
        legs = {side: [{k: getattr(g, _FIELD_OF[k]) for k in LEG_KEYS} for g in self.leg(side)] for side in LEGS}
        touched: dict[tuple[str, str, int], str] = {}
        for name, value in values.items():
            if name in torso:
                x = to_number(value, source=source, field=name, min=None if name == "th_b" else 0.0,
                              hint="" if name == "th_b" else NONNEGATIVE_HINT)
                torso[name] = math.radians(x) if name == "th_b" else x
                continue
            sides, key, s = _parse_name(name, source)
            if value is None and key == "th_l":
                x = None
            else:
                x = to_number(value, source=source, field=name, min=None if key in _ANGLES else 0.0,
                              hint="" if key in _ANGLES else NONNEGATIVE_HINT)
                if key in _ANGLES:
                    x = math.radians(x)
            for side in sides:
                if (side, key, s) in touched:
                    raise ConfigError(f"{source}: {name}: {side} leg's {key}@{s} is also set by {touched[side, key, s]}")
                touched[side, key, s] = name
                legs[side][s - 1][key] = x
        for side in LEGS:
            for s, row in zip(LEG_STATES, legs[side]):
                if row["th_l"] is None and (row["k_d2"] != 0.0 or row["b_d2"] != 0.0):
                    raise ConfigError(
                        f"{source}: {side} leg, state {s}: th_l is unset ('-') but k_d2 = {row['k_d2']:g},"
                        f" b_d2 = {row['b_d2']:g}; set th_l@{s} too"
                    )
        return replace(
            self,
            th_b=torso["th_b"],
            k_torso=torso["k_d1"],
            b_torso=torso["b_d1"],
            right=tuple(LegStateGains(**{_FIELD_OF[k]: v for k, v in row.items()}) for row in legs["right"]),
            left=tuple(LegStateGains(**{_FIELD_OF[k]: v for k, v in row.items()}) for row in legs["left"]),
        )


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


def _parse_name(name: Any, source: str) -> tuple[tuple[str, ...], str, int]:
    """Flat per-state name -> (legs, column, state)."""
    match = _NAME_RE.match(name) if isinstance(name, str) else None
    if match is None:
        raise ConfigError(f"{source}: {show_value(name)}: unknown gain name; {_NAME_HELP}")
    side, key, s = match.groups()
    return ((side,) if side else LEGS), key, int(s)


def _number_out(x: float) -> float | int:
    """A float for YAML, integral values as int (400 rather than 400.0)."""
    return int(x) if x.is_integer() and abs(x) < 2**53 else x


def _degrees_out(rad: float) -> float | int:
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
