"""Controller gains: the spring-damper parameters of Tables II and III, eqs. (16)-(17).

Units inside walktune are SI with radians: stiffness k in N m/rad, damping b
in N m s/rad, attraction angles in rad (absolute from the world +x axis,
model.md). The paper writes k "in N m" and angles in degrees; the gain files
(`walktune.controller.gains_io`) and the flat names of the tuning studies
(`walktune.controller.gain_names`) keep the paper's degrees.

This module holds the full gain set, built from the rows of
`walktune.controller.leg_gains` (which also holds the rules on the fields:
the unset-thigh rule of Table II's "-", the angle limits), and its numeric
views in the layout of `walktune.controller.gain_layout`. The methods
`from_yaml`, `to_yaml`, `from_dict`, `to_dict`, `load_with_provenance`
(gains_io) and `names`, `get`, `with_values` (controller.gain_names) are thin
entries into those modules, which know nothing of this class.
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from walktune.controller import gain_layout as layout
from walktune.controller.gain_layout import LEG_STATES, LEGS
from walktune.controller.gain_names import flat_names, get_value, with_values
from walktune.controller.gains_io import gain_fields_from_dict, gains_to_dict, read_gain_file, write_gains
from walktune.controller.leg_gains import LegStateGains, check_value
from walktune.errors import ConfigError

__all__ = ["Gains"]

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
            object.__setattr__(self, name, check_value(owner, name, getattr(self, name), "gain"))
        object.__setattr__(self, "th_b", check_value(owner, "th_b", self.th_b, "angle"))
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
        """Build the gains from a mapping in the YAML layout (`walktune.controller.gains_io`);
        errors are one-line ConfigErrors naming `source` and the field."""
        return cls(**gain_fields_from_dict(d, source=source))

    @classmethod
    def from_yaml(cls, path: str | os.PathLike[str]) -> Gains:
        """Load a gain file (`walktune.controller.gains_io`; any `provenance:` in it is ignored)."""
        return cls.load_with_provenance(path)[0]

    @classmethod
    def load_with_provenance(cls, path: str | os.PathLike[str]) -> tuple[Gains, dict[str, Any]]:
        """Load a gain file; returns (gains, its `provenance:` mapping or {})
        (`walktune.controller.gains_io.read_gain_file`)."""
        fields, provenance = read_gain_file(path)
        return cls(**fields), provenance

    def to_dict(self) -> dict[str, Any]:
        """See `walktune.controller.gains_io.gains_to_dict`."""
        return gains_to_dict(self)

    def to_yaml(self, path: str | os.PathLike[str], provenance: Mapping[str, Any] | None = None) -> None:
        """See `walktune.controller.gains_io.write_gains`."""
        write_gains(self, path, provenance=provenance)

    # ---- entries into controller.gain_names (flat names, degrees) -----------

    def names(self, per_leg: bool = False) -> list[str]:
        """See `walktune.controller.gain_names.flat_names`."""
        return flat_names(self, per_leg=per_leg)

    def get(self, name: str) -> float:
        """See `walktune.controller.gain_names.get_value` (angles in DEGREES)."""
        return get_value(self, name)

    def with_values(self, values: Mapping[str, float | None], source: str = "with_values") -> Gains:
        """See `walktune.controller.gain_names.with_values` (angles in DEGREES)."""
        new: Gains = with_values(self, values, source=source)
        return new
