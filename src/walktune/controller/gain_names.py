"""Flat names of the gain-table entries, the coordinates of a tuning study.

A study's `space:` (`walktune.tuning.space`), the sweeps of the experiments
and `walktune sweep --grid` name single entries of a `walktune.Gains`:

- 'th_b', 'k_d1', 'b_d1': the torso's (they never switch);
- 'KEY@STATE', e.g. 'k_d2@1': a leg column (KEY in k_d2 k_d3 k_d4 b_d2
  b_d3 b_d4 th_l th_a) in leg state 1-4, both legs tied;
- 'right.KEY@STATE' / 'left.KEY@STATE': one leg.

Values are in N m/rad, N m s/rad and DEGREES for the angles (th_b, th_l@S,
th_a@S), the units of the gain files and of the studies.
"""
from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from walktune.config import NONNEGATIVE_HINT, show_value, to_number
from walktune.controller.gain_layout import LEG_KEYS, LEG_STATES, LEGS
from walktune.controller.gains_io import ANGLE_HINT, degrees_out
from walktune.controller.leg_gains import ANGLE_LIMIT_DEG, FIELD_OF, LegStateGains, unset_thigh_problem
from walktune.errors import ConfigError

__all__ = ["TORSO_NAMES", "flat_names", "get_value", "with_values", "parse_name", "is_angle"]

#: The torso's flat names.
TORSO_NAMES = ("th_b", "k_d1", "b_d1")
_NAME_RE = re.compile(r"^(?:(right|left)\.)?(" + "|".join(LEG_KEYS) + r")@([1-4])$")
_NAME_HELP = (
    "names are th_b, k_d1, b_d1, KEY@STATE (both legs) or right.KEY@STATE / left.KEY@STATE,"
    f" with KEY one of {', '.join(LEG_KEYS)} and STATE 1-4"
)


def is_angle(name: str) -> bool:
    """True for the flat names of angles (th_b, [side.]th_l@S, [side.]th_a@S), in degrees."""
    return name.split(".", 1)[-1].startswith(("th_b", "th_l@", "th_a@"))


def parse_name(name: Any, source: str) -> tuple[tuple[str, ...], str, int]:
    """A flat per-state name -> (legs, column, state); ConfigError naming `source` otherwise."""
    match = _NAME_RE.match(name) if isinstance(name, str) else None
    if match is None:
        raise ConfigError(f"{source}: {show_value(name)}: unknown gain name; {_NAME_HELP}")
    side, key, s = match.groups()
    return ((side,) if side else LEGS), key, int(s)


def flat_names(gains: Any, *, per_leg: bool = False) -> list[str]:
    """The tunable scalars' flat names of a gain set.

    'th_b', 'k_d1', 'b_d1', then per state 1-4 the columns of LEG_KEYS as
    'k_d2@1' ... 'th_a@4' (both legs tied), or, with per_leg=True,
    'right.k_d2@1' ... 'left.th_a@4'. An unset th_l (state 4's "-") is
    left out.
    """
    out = list(TORSO_NAMES)
    groups = [(f"{side}.", (side,)) for side in LEGS] if per_leg else [("", LEGS)]
    for prefix, sides in groups:
        for s in LEG_STATES:
            for key in LEG_KEYS:
                if key == "th_l" and any(gains.leg(side)[s - 1].th_l is None for side in sides):
                    continue
                out.append(f"{prefix}{key}@{s}")
    return out


def get_value(gains: Any, name: str) -> float:
    """The value of a flat name; angles in DEGREES, gains in N m/rad, N m s/rad.

    A tied name whose legs differ, or an unset th_l, raises ConfigError.
    """
    if name == "th_b":
        return degrees_out(gains.th_b)
    if name in ("k_d1", "b_d1"):
        return float(gains.k_torso if name == "k_d1" else gains.b_torso)
    sides, key, s = parse_name(name, "Gains.get")
    values = [getattr(gains.leg(side)[s - 1], FIELD_OF[key]) for side in sides]
    if any(v is None for v in values):
        raise ConfigError(f"Gains.get: {name} is not set in this gain set (Table II's '-', where k_d2 = b_d2 = 0)")
    if len(set(values)) > 1:
        raise ConfigError(
            f"Gains.get: {name} differs between the legs ({', '.join(f'{sd} {v:g}' for sd, v in zip(sides, values))});"
            f" ask for right.{name} or left.{name}"
        )
    return degrees_out(values[0]) if is_angle(name) else values[0]


def _value(name: str, value: Any, source: str) -> float:
    """A flat value checked as the file loader checks it: gains >= 0, angles
    (degrees) within ANGLE_LIMIT_DEG; returned in SI and rad."""
    if is_angle(name):
        x = to_number(value, source=source, field=name, min=-ANGLE_LIMIT_DEG, max=ANGLE_LIMIT_DEG, hint=ANGLE_HINT)
        return math.radians(x)
    return to_number(value, source=source, field=name, min=0.0, hint=NONNEGATIVE_HINT)


def with_values(gains: Any, values: Mapping[str, float | None], *, source: str = "with_values") -> Any:
    """A new Gains with the flat names in `values` set (angles in DEGREES).

    Tied names ('k_d2@1') set both legs, 'right.'/'left.' names one leg;
    giving both for the same entry is an error. th_l may be set to None
    only where k_d2 = b_d2 = 0 in the result. Unknown names, bad numbers,
    negative gains and angles beyond 360 degrees raise a one-line
    ConfigError naming `source` and the entry.
    """
    torso = {"th_b": gains.th_b, "k_d1": gains.k_torso, "b_d1": gains.b_torso}
    legs = {side: [{k: getattr(g, FIELD_OF[k]) for k in LEG_KEYS} for g in gains.leg(side)] for side in LEGS}
    touched: dict[tuple[str, str, int], str] = {}
    for name, value in values.items():
        if name in torso:
            torso[name] = _value(name, value, source)
            continue
        sides, key, s = parse_name(name, source)
        x = None if value is None and key == "th_l" else _value(name, value, source)
        for side in sides:
            if (side, key, s) in touched:
                raise ConfigError(f"{source}: {name}: {side} leg's {key}@{s} is also set by {touched[side, key, s]}")
            touched[side, key, s] = name
            legs[side][s - 1][key] = x
    for side in LEGS:
        for s, row in zip(LEG_STATES, legs[side]):
            problem = unset_thigh_problem(row["k_d2"], row["b_d2"]) if row["th_l"] is None else ""
            if problem:
                raise ConfigError(f"{source}: {side} leg, state {s}: {problem}; set th_l@{s} too")
    return replace(
        gains,
        th_b=torso["th_b"],
        k_torso=torso["k_d1"],
        b_torso=torso["b_d1"],
        right=tuple(LegStateGains(**{FIELD_OF[k]: v for k, v in row.items()}) for row in legs["right"]),
        left=tuple(LegStateGains(**{FIELD_OF[k]: v for k, v in row.items()}) for row in legs["left"]),
    )
