"""Controller gains: the spring-damper parameters of Tables II and III, eqs. (16)-(17).

Units inside walktune are SI with radians: stiffness k in N m/rad, damping b
in N m s/rad, attraction angles in rad (absolute from the world +x axis,
model.md). The paper writes k "in N m" and angles in degrees; the gain files
(`walktune.controller.gains_io`) and the flat names of the tuning studies
(`walktune.tuning.gain_names`) keep the paper's degrees.

This module holds the frozen dataclasses and the facts about their fields:
the unset-thigh rule (Table II's "-"), the angle limits, and the numeric
views in the layout of `walktune.controller.gain_layout`. The methods
`from_yaml`, `to_yaml`, `from_dict`, `to_dict`, `load_with_provenance`
(gains_io) and `names`, `get`, `with_values` (tuning.gain_names) are thin
entries into those modules.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from walktune.config import NONNEGATIVE_HINT, to_number
from walktune.controller import gain_layout as layout
from walktune.controller.gain_layout import LEG_KEYS, LEG_STATES, LEGS
from walktune.errors import ConfigError

__all__ = [
    "Gains",
    "LegStateGains",
    "LEG_STATES",
    "LEG_KEYS",
    "LEGS",
    "FIELD_OF",
    "ANGLE_KEYS",
    "ANGLE_LIMIT_DEG",
    "ANGLE_RANGE_DEG",
    "unset_thigh_problem",
    "angle_range_problem",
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


def _check_value(owner: str, name: str, value: Any, kind: str) -> float:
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
            object.__setattr__(self, name, _check_value(owner, name, getattr(self, name), "gain"))
        object.__setattr__(self, "th_a", _check_value(owner, "th_a", self.th_a, "angle"))
        if self.th_l is None:
            problem = unset_thigh_problem(self.k_hip, self.b_hip)
            if problem:
                raise ConfigError(f"{owner}: th_l = None: {problem}")
        else:
            object.__setattr__(self, "th_l", _check_value(owner, "th_l", self.th_l, "angle"))

    def as_tuple(self) -> tuple[float, ...]:
        """The columns (8,) in `gain_layout.LEG_KEYS` order, SI and rad; th_l None -> 0.0."""
        return tuple(
            0.0 if getattr(self, FIELD_OF[k]) is None else getattr(self, FIELD_OF[k]) for k in LEG_KEYS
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
    _legs: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for name in ("k_torso", "b_torso"):
            object.__setattr__(self, name, _check_value(owner, name, getattr(self, name), "gain"))
        object.__setattr__(self, "th_b", _check_value(owner, "th_b", self.th_b, "angle"))
        object.__setattr__(self, "right", _legs_tuple(owner, "right", self.right))
        object.__setattr__(self, "left", _legs_tuple(owner, "left", self.left))
        legs = np.array([[g.as_tuple() for g in self.leg(side)] for side in LEGS], dtype=float)
        legs.setflags(write=False)
        object.__setattr__(self, "_legs", legs)

    # ---- numeric views (walktune.controller.gain_layout) -------------------

    @property
    def torso(self) -> tuple[float, float, float]:
        """(k_d1, b_d1, th_b): N m/rad, N m s/rad, rad."""
        return (self.k_torso, self.b_torso, self.th_b)

    def vector(self, state_r: int, state_l: int) -> np.ndarray:
        """Gain vector g (19,) for the legs' current states (`gain_layout`):
        [k_d1, b_d1, th_b, then the right leg's (k_d2, k_d3, k_d4, b_d2,
        b_d3, b_d4, th_l, th_a) in state_r, then the left leg's in state_l];
        N m/rad, N m s/rad, rad; an unset th_l (state 4's "-") is 0.0, where
        its spring and damper are zero anyway. state_r, state_l: 1-4.
        """
        if state_r not in LEG_STATES or state_l not in LEG_STATES:
            raise ValueError(f"Gains.vector: leg states must be 1-4, got ({state_r!r}, {state_l!r})")
        return layout.pack_vector(self.torso, self._legs[0, int(state_r) - 1], self._legs[1, int(state_l) - 1])

    def table(self) -> np.ndarray:
        """The gain table (67,) of every state (`gain_layout`), as the compiled kernels read it."""
        return layout.pack_table(self.torso, self._legs)

    def leg_table(self) -> np.ndarray:
        """All per-leg gains (2, 4, 8): [leg (right, left), state 1-4, column
        in `gain_layout.LEG_KEYS` order], SI and rad, unset th_l as 0.0 (a copy)."""
        return self._legs.copy()

    def leg(self, side: str) -> tuple[LegStateGains, ...]:
        """The four LegStateGains of 'right' or 'left'."""
        if side not in LEGS:
            raise ValueError(f"Gains.leg: side must be 'right' or 'left', got {side!r}")
        return self.right if side == "right" else self.left

    @property
    def symmetric(self) -> bool:
        """True when both legs use the same table."""
        return self.right == self.left

    # ---- entries into gains_io (YAML) ---------------------------------------

    @classmethod
    def from_dict(cls, d: Mapping[str, Any], source: str = "<dict>") -> Gains:
        """See `walktune.controller.gains_io.gains_from_dict`."""
        from walktune.controller.gains_io import gains_from_dict

        return gains_from_dict(d, source=source)

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> Gains:
        """Load a gain file (`walktune.controller.gains_io.load_gains`)."""
        from walktune.controller.gains_io import load_gains

        return load_gains(path)

    @classmethod
    def load_with_provenance(cls, path: str | os.PathLike[str]) -> tuple[Gains, dict[str, Any]]:
        """See `walktune.controller.gains_io.load_gains_with_provenance`."""
        from walktune.controller.gains_io import load_gains_with_provenance

        return load_gains_with_provenance(path)

    def to_dict(self) -> dict[str, Any]:
        """See `walktune.controller.gains_io.gains_to_dict`."""
        from walktune.controller.gains_io import gains_to_dict

        return gains_to_dict(self)

    def to_yaml(self, path: str | os.PathLike[str], provenance: Mapping[str, Any] | None = None) -> None:
        """See `walktune.controller.gains_io.write_gains`."""
        from walktune.controller.gains_io import write_gains

        write_gains(self, path, provenance=provenance)

    # ---- entries into tuning.gain_names (flat names, degrees) ---------------

    def names(self, per_leg: bool = False) -> list[str]:
        """See `walktune.tuning.gain_names.flat_names`."""
        from walktune.tuning.gain_names import flat_names

        return flat_names(self, per_leg=per_leg)

    def get(self, name: str) -> float:
        """See `walktune.tuning.gain_names.get_value` (angles in DEGREES)."""
        from walktune.tuning.gain_names import get_value

        return get_value(self, name)

    def with_values(self, values: Mapping[str, float | None], source: str = "with_values") -> Gains:
        """See `walktune.tuning.gain_names.with_values` (angles in DEGREES)."""
        from walktune.tuning.gain_names import with_values

        return with_values(self, values, source=source)
