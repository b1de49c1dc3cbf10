"""The declared layouts of the plant's vectors: state x, parameters p, guards, aux.

Each vector is a sequence of named entries (name, size, unit, doc); the
offsets and slices are generated from the declaration, and every reader
(the kernels' builder, the simulator, the mode selection, the metrics, the
controller model, the tests) reads them by name:

    P.slice("act")        # slice(0, 6)
    P.index("slope")      # 20 + 67
    P.put(p, "act", [1, 1, 0, 0, 0, 0])
    GUARDS.slice("fall")  # the three fall guards
    P.build({"gains": table, "anchors": anchors})  # every other entry: its default

A `Layout` is immutable; `pack`/`unpack` round-trip a dict of entries. Every
entry of P declares a default (the paper's world: level ground, no push, an
exact controller model, the paper's actuators, feet that never slip), so the
simulator and the optimiser build p with `filled`/`build` and set only what
they choose: a new entry with a default needs no edit in either.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any
from dataclasses import dataclass

import numpy as np

from walktune.ground.terrain import MAX_STEPS, N_FOURIER
from walktune.plant.terrain_params import terrain_entries

__all__ = ["AUX", "FALL_REASONS", "FORCE_ROWS", "GUARDS", "NX", "Entry", "Layout", "P"]


@dataclass(frozen=True)
class Entry:
    """One entry of a vector: name, size (number of scalars), unit, doc, and
    its default (in `unit`): one number for every scalar, a tuple of `size`
    numbers, or None (no default: whoever builds the vector must give it)."""

    name: str
    size: int
    unit: str
    doc: str
    default: float | tuple[float, ...] | None = None


class Layout:
    """A vector made of named entries, laid out in declaration order.

    name: the vector's name; entries: `Entry` in order. `size` is the total
    length; `slice(name)` / `index(name)` give where an entry lives.
    """

    def __init__(self, name: str, entries: tuple[Entry, ...]):
        names = [e.name for e in entries]
        if len(set(names)) != len(names):
            raise ValueError(f"layout {name}: duplicate entry names")
        if any(e.size <= 0 for e in entries):
            raise ValueError(f"layout {name}: every entry needs a positive size")
        for e in entries:
            if isinstance(e.default, tuple) and len(e.default) != e.size:
                raise ValueError(f"layout {name}: entry {e.name!r} has size {e.size} but a default of "
                                 f"{len(e.default)} numbers")
        self.name = name
        self.entries = tuple(entries)
        self._slices: dict[str, slice] = {}
        off = 0
        for e in entries:
            self._slices[e.name] = slice(off, off + e.size)
            off += e.size
        self.size = off

    def __repr__(self) -> str:
        return f"Layout({self.name!r}, size={self.size}, entries={[e.name for e in self.entries]})"

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.entries)

    def entry(self, name: str) -> Entry:
        for e in self.entries:
            if e.name == name:
                return e
        raise KeyError(f"layout {self.name} has no entry {name!r} (entries: {', '.join(self.names)})")

    def slice(self, name: str) -> slice:
        """Where entry `name` lives in the vector."""
        try:
            return self._slices[name]
        except KeyError:
            raise KeyError(f"layout {self.name} has no entry {name!r} (entries: {', '.join(self.names)})") from None

    def index(self, name: str, i: int = 0) -> int:
        """Position of scalar i of entry `name`."""
        s = self.slice(name)
        if not 0 <= i < s.stop - s.start:
            raise IndexError(f"layout {self.name}: entry {name!r} has size {s.stop - s.start}, no scalar {i}")
        return int(s.start + i)

    def name_of(self, index: int) -> tuple[str, int]:
        """(entry name, position within it) of a scalar index: the inverse of `index`."""
        for e in self.entries:
            s = self._slices[e.name]
            if s.start <= index < s.stop:
                return e.name, index - s.start
        raise IndexError(f"layout {self.name}: index {index} outside 0..{self.size - 1}")

    def get(self, vec: Any, name: str) -> Any:
        """Entry `name` of a vector (numpy array, CasADi SX/MX, or rows of a 2-D array)."""
        return vec[self.slice(name)]

    def put(self, vec: np.ndarray, name: str, value: Any) -> None:
        """Write entry `name` of a numpy vector in place."""
        vec[self.slice(name)] = value

    def pack(self, values: Mapping[str, object], fill: float = 0.0) -> np.ndarray:
        """A vector (size,) from a dict of entries (missing ones: `fill`)."""
        unknown = set(values) - set(self.names)
        if unknown:
            raise KeyError(f"layout {self.name} has no entries {sorted(unknown)}")
        out = np.full(self.size, float(fill))
        for k, v in values.items():
            out[self.slice(k)] = v
        return out

    def default(self, name: str) -> np.ndarray:
        """The declared default of entry `name` (size,) (a KeyError if it declares none)."""
        e = self.entry(name)
        if e.default is None:
            raise KeyError(f"layout {self.name}: entry {name!r} declares no default")
        return np.broadcast_to(np.asarray(e.default, dtype=float), (e.size,)).copy()

    def filled(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """Every entry, in order: its value in `values` (numbers, numpy or
        CasADi, left as given), else its declared default (a numpy array).
        Refuses a name the layout does not have, and an entry with no
        default that `values` does not give."""
        unknown = set(values) - set(self.names)
        if unknown:
            raise KeyError(f"layout {self.name} has no entries {sorted(unknown)} (entries: {', '.join(self.names)})")
        missing = [e.name for e in self.entries if e.name not in values and e.default is None]
        if missing:
            raise KeyError(f"layout {self.name}: entries {missing} have no default and were not given")
        return {e.name: values[e.name] if e.name in values else self.default(e.name) for e in self.entries}

    def build(self, values: Mapping[str, object]) -> np.ndarray:
        """A numpy vector (size,): `values` over the declared defaults (`filled`)."""
        return self.pack(self.filled(values))

    def unpack(self, vec: Any) -> dict[str, np.ndarray]:
        """The entries of a vector (size,) as a dict of arrays."""
        vec = np.asarray(vec, float)
        if vec.shape != (self.size,):
            raise ValueError(f"layout {self.name}: expected shape ({self.size},), got {vec.shape}")
        return {e.name: vec[self._slices[e.name]].copy() for e in self.entries}


#: The state x: q (9,) and qd (9,) of the model (`walktune.model`): the one
#: definition in Python (the C driver's copy is checked against it, `walktune.sim.adaptive`).
NX = 18

#: the P entries of flat ground along the ground line (slope, profiled, terrain)
_FLAT = {name: np.asarray(value, dtype=float) for name, value in terrain_entries(None).items()}

#: The kernels' parameter vector p: the mode's flags, the gain table, the
#: environment and the controller's model error. The defaults are the
#: paper's world (level flat ground, no push, the exact model, the paper's
#: ideal actuators, feet that never slip) and `walktune.SimOptions`' numerics;
#: the mode's flags, the gain table and the anchors default to zeros (nothing
#: held, no gains: every rollout and the optimiser set them).
P = Layout("p", (
    Entry("act", 6, "1", "plant's active constraints (0/1, CONSTRAINTS order)", 0.0),
    Entry("slide", 6, "1", "constraints held with zero force by the controller's equivalent control "
                           "(`joints` only; a subset of act)", 0.0),
    Entry("mon", 6, "1", "1 where the force of an active constraint is watched (0 for a locked knee)", 0.0),
    Entry("fwd", 2, "1", "1 where the leg's ankle is ahead of the hip along the ground (right, left)", 0.0),
    Entry("gains", 67, "N m/rad, N m s/rad, rad", "the gain table of `walktune.plant.gains.gain_table`: "
                                                  "k_d1, b_d1, th_b, then per leg the 8 entries of states 1-4", 0.0),
    Entry("slope", 1, "rad", "angle of the ground line, positive uphill (the terrain's profile is measured from it)",
          float(_FLAT["slope"])),
    Entry("fx", 1, "N", "push force on the torso CoM along world x", 0.0),
    Entry("fy", 1, "N", "push force on the torso CoM along world y", 0.0),
    Entry("anchors", 4, "m", "no-slip anchors of toe_r, heel_r, toe_l, heel_l along the ground line", 0.0),
    Entry("baumgarte", 1, "1/s", "Baumgarte rate w of the drift terms", 100.0),
    Entry("h_min", 1, "m", "torso CoM height under which the biped has fallen", 0.8),
    Entry("blend_states", 1, "1", "1: the equivalent control blends the controllers of the leg states with "
                                  "and without each sliding constraint; 0: both use the current mode's", 1.0),
    Entry("err_M", 81, "1", "controller-model multipliers of M (9 x 9, row-major), eq. (15) only", 1.0),
    Entry("err_A", 90, "1", "controller-model multipliers of A (10 x 9, ROWS order, row-major), eq. (15) only", 1.0),
    Entry("profiled", 1, "1", "1 where the ground has a height profile (not one straight line; the ground "
                              "variants read it: `walktune.plant.terrain`)",
          float(_FLAT["profiled"])),
    Entry("terrain", 2 + 2 * MAX_STEPS + 3 * N_FOURIER, "1, m, 1/m, rad",
          "the height profile along the ground line (`walktune.plant.terrain.terrain_entries`): grade, step "
          "heights and positions, step rate 1/w, Fourier amplitudes, wavenumbers, phases",
          tuple(float(v) for v in _FLAT["terrain"])),
    # the robot's actuators (`walktune.robot`; read by the variants with
    # actuators only, `PlantVariant.actuators`; the paper's values inf, inf,
    # 0, 0, 0, 0 would leave every output unchanged)
    Entry("u_max", 6, "N m", "peak torque of each joint (u order); inf: no limit", math.inf),
    Entry("w_noload", 6, "rad/s", "no-load speed of each joint's torque-speed line; inf: no torque-speed limit",
          math.inf),
    Entry("rotor", 6, "kg m^2", "reflected rotor inertia of each joint: M += rotor_j d_j^T d_j", 0.0),
    Entry("visc", 6, "N m s/rad", "viscous joint friction", 0.0),
    Entry("coulomb", 6, "N m", "Coulomb joint friction (sign smoothed over `walktune.robot.actuation.COULOMB_EPS`)",
          0.0),
    Entry("copper", 6, "W/(N m)^2", "copper loss per squared joint torque, R / (k_t G)^2", 0.0),
    Entry("u_hold", 6, "N m", "the sampled controller's held torques (the 'held' variant only; written by the "
                              "compiled driver at each sample)", 0.0),
    # Coulomb friction at the feet (read by the friction variants only,
    # `PlantVariant.friction`; the others hold every held point without slip)
    Entry("mu", 1, "1", "Coulomb friction coefficient of the feet on the ground (inf: they never slip)", math.inf),
    Entry("slip", 2, "1", "per foot (right, left): 0 sticking, +1 / -1 slipping forward / backward along the "
                          "ground tangent (the sign s of its slip velocity)", 0.0),
))

#: The guard vector: an event fires where a guard crosses below minus its
#: threshold (the sign convention of `walktune.sim.guards`, built in `walktune.plant.guards`).
GUARDS = Layout("guards", (
    Entry("contact", 6, "N or m (rad for knees)", "per constraint: its force while held and watched, its gap "
                                                  "while free, BIG while held and not watched or sliding"),
    Entry("slide_lo", 6, "1 or N", "sliding constraints: blend alpha ('blend') or KKT multiplier nu ('qp'); BIG "
                                   "elsewhere"),
    Entry("slide_hi", 6, "1 or N", "sliding constraints: 1 - alpha ('blend') or release force ('qp'); BIG "
                                   "elsewhere"),
    Entry("fall", 3, "m", "torso CoM height - h_min, right knee height, left knee height"),
    Entry("forward", 2, "m", "a free leg with the knee at its stop: signed ankle-ahead-of-hip distance "
                             "(positive while fwd holds); BIG elsewhere"),
    Entry("stick", 2, "N", "per foot on the ground and sticking: mu F_n - |F_t| (friction variants; stick -> "
                           "slip where it crosses zero); BIG elsewhere"),
    Entry("slip", 2, "m/s", "per slipping foot: s v_t, its slip speed (friction variants; slip -> stick where it "
                            "crosses zero); BIG elsewhere"),
))

#: The aux vector: per-sample outputs of the kernels (metrics, mode selection).
AUX = Layout("aux", (
    Entry("u", 6, "N m", "joint torques of eq. (15) (in `ideal`: those eq. (15) would apply)"),
    Entry("omega", 6, "rad/s", "joint rates E^T qd"),
    Entry("tau_el", 7, "N m", "torques of the seven spring-damper elements, eq. (16)"),
    Entry("omega_el", 7, "rad/s", "rates of the seven elements"),
    Entry("lam", 10, "N or N m", "constraint multipliers of eq. (7), ROWS order"),
    Entry("gdd", 6, "m/s^2 or rad/s^2", "gap accelerations of the six constraints"),
    Entry("pull", 1, "N", "least normal force under the eq. (15) torques (negative: the ground pulls)"),
    Entry("alpha", 6, "1 or N", "blend of the 'slide' variant, or release forces of 'qp'"),
    Entry("nu", 6, "N", "KKT multipliers of 'qp' (a copy of alpha otherwise)"),
    Entry("gap", 6, "m or rad", "gaps of the six constraints (CONSTRAINTS order)"),
    Entry("gap_rate", 6, "m/s or rad/s", "normal rates of the six constraints (the normal and knee rows of A qd)"),
    Entry("tangential", 4, "m", "positions of the four contact points along the ground"),
    Entry("ahead", 2, "m", "ankle ahead of the hip along the ground, right and left leg"),
    Entry("u_cut", 6, "N m", "what the actuators' limits cut from the torques of eq. (15) (u is what they "
                             "apply); 0 without a robot's actuators"),
    Entry("loss", 2, "W", "copper loss of the motors, power dissipated by the joint friction"),
    # the feet's friction (friction variants; zeros in the others)
    Entry("slip", 2, "1", "per foot: the slip sign s of the mode (0 sticking)"),
    Entry("f_t", 2, "N", "per foot: the ground's force along the tangent (sticking: the no-slip multiplier; "
                         "slipping: -mu s F_n)"),
    Entry("v_t", 2, "m/s", "per foot: the velocity of its held point (the toe if held, else the heel) along the "
                           "ground tangent"),
    Entry("a_t", 2, "m/s^2", "per foot: that point's acceleration along the tangent"),
))

#: Rows of lam (ROWS order) that carry the force of each constraint
#: (CONSTRAINTS order): the four normal rows and the two knee-stop rows.
FORCE_ROWS = (0, 1, 2, 3, 8, 9)

#: What each fall guard means, in GUARDS "fall" order.
FALL_REASONS = ("torso centre of mass too low", "right knee touched the ground", "left knee touched the ground")
