"""The gains of one leg in one leg state (a row of Table II / III) and the rules on every gain entry.

Units are SI with radians inside (N m/rad, N m s/rad, rad); the angle
limits are in degrees, the unit of the gain files and the flat names.
`walktune.controller.gains` builds the full gain set from these rows.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from walktune.config import NONNEGATIVE_HINT, to_number
from walktune.controller.gain_layout import LEG_KEYS
from walktune.errors import ConfigError

__all__ = [
    "LegStateGains",
    "FIELD_OF",
    "ANGLE_KEYS",
    "ANGLE_LIMIT_DEG",
    "ANGLE_RANGE_DEG",
    "unset_thigh_problem",
    "angle_range_problem",
    "check_value",
]

#: The LegStateGains field of each paper column.
FIELD_OF = dict(zip(LEG_KEYS, ("k_hip", "k_knee", "k_ankle", "b_hip", "b_knee", "b_ankle", "th_l", "th_a")))
#: The angle entries (paper names): degrees in files and flat names, rad inside.
ANGLE_KEYS = ("th_b", "th_l", "th_a")
#: An angle beyond a full turn either way is an error (a typo such as
#: th_l: 6800, or a value meant in other units), degrees.
ANGLE_LIMIT_DEG = 360.0
#: The physically meaningful range of each angle, degrees; a file outside it
#: loads with a warning. th_b (torso axis, hip -> top) and th_l (thigh,
#: knee -> hip), absolute from +x: pointing upward, (0, 180), upright 90.
#: th_a (relative ankle, 0 = foot perpendicular to the shank): within a
#: quarter turn either way. Tables II-III (th_b 84-87.5, th_l 67-125, th_a
#: 0-10) and the slope gains (th_b 80-90, th_l 128, th_a 15) lie inside.
ANGLE_RANGE_DEG = {"th_b": (0.0, 180.0), "th_l": (0.0, 180.0), "th_a": (-90.0, 90.0)}


def unset_thigh_problem(k_hip: float, b_hip: float) -> str:
    """The rule of Table II's "-": th_l may be unset (None, YAML null) only
    where the hip spring and damper are zero, k_d2 = b_d2 = 0. Returns ''
    when an unset th_l is allowed, else the reason it is not (callers add
    where)."""
    if k_hip == 0.0 and b_hip == 0.0:
        return ""
    return (f"th_l may be unset ('-') only where k_d2 = b_d2 = 0 (Table II's '-');"
            f" here k_d2 = {k_hip:g}, b_d2 = {b_hip:g}")


def angle_range_problem(key: str, degrees: float) -> str:
    """'' when the angle `key` (th_b, th_l, th_a) at `degrees` lies in its
    ANGLE_RANGE_DEG, else a short note for a warning."""
    low, high = ANGLE_RANGE_DEG[key]
    if low <= degrees <= high:
        return ""
    return f"outside the physically meaningful range [{low:g}, {high:g}] deg for {key}"


def check_value(owner: str, name: str, value: Any, kind: str) -> float:
    """A gain ('gain': finite, >= 0) or an angle ('angle': finite, rad, at most ANGLE_LIMIT_DEG)."""
    if kind == "gain":
        return to_number(value, source=owner, field=name, min=0.0, hint=NONNEGATIVE_HINT)
    limit = math.radians(ANGLE_LIMIT_DEG)
    return to_number(value, source=owner, field=name, min=-limit, max=limit,
                     hint=f"rad; at most {ANGLE_LIMIT_DEG:g} deg either way")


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
            object.__setattr__(self, name, check_value(owner, name, getattr(self, name), "gain"))
        object.__setattr__(self, "th_a", check_value(owner, "th_a", self.th_a, "angle"))
        if self.th_l is None:
            problem = unset_thigh_problem(self.k_hip, self.b_hip)
            if problem:
                raise ConfigError(f"{owner}: th_l = None: {problem}")
        else:
            object.__setattr__(self, "th_l", check_value(owner, "th_l", self.th_l, "angle"))

    def as_tuple(self) -> tuple[float, ...]:
        """The columns (8,) in `gain_layout.LEG_KEYS` order, SI and rad; th_l None -> 0.0."""
        return tuple(
            0.0 if getattr(self, FIELD_OF[k]) is None else getattr(self, FIELD_OF[k]) for k in LEG_KEYS
        )
