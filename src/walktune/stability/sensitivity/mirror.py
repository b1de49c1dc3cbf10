"""A contact mode's lane kernels through the library of its left-right mirror image (`MirroredLaneKernels`).

The biped's two legs are the same segments (Table I: one thigh, shank and
foot for both), and the flow of eq. (7), the torques of eq. (15), Q_d of
eqs. (16)-(17), the guards and the joint power are built leg by leg with
the same expressions. Swapping the legs is then a symmetry of the plant:
with S the permutation of the 18-state that swaps (th1, th2, th3) and
(th4, th5, th6) and their rates (`walktune.stability.coordinates.mirror`;
no sign changes: the angles are absolute, both legs in the same plane),
Sp the permutation of p that swaps every per-leg entry (`P_ORDER`) and Sg
that of the guards (`GUARD_ORDER`),

    f(S x, Sp p) = S f(x, p),  g(S x, Sp p) = Sg g(x, p),  pw(S x, Sp p) = pw(x, p)

and, differentiating, the tangents along (S v, Sp w) are S (f_x v + f_p w),
Sg (g_x v + g_p w) and the power's own. A stride's contact modes come in
such pairs (the right leg's stance and the left's: a54 / a57, a19 / a44,
...), so one lane library serves a mode and its mirror image: the mirror
mode is evaluated by the library of the `canonical` one with its inputs
mirrored (states, state tangents and p's tangent rows; the tangent columns
are directions, they stay) and its outputs un-mirrored. In exact arithmetic
the same numbers; in doubles the library sums and orders the legs' terms the
other way round (round-off, tested against the mode's own library on real
strides in `tests/test_lane_mirror.py`).

Every entry of P is classified here (`P_ENTRIES`: per constraint, per point,
per leg, per joint, the gain table's legs, the controller model's rows and
columns, or shared); a P with an entry this module does not know has no mirror
(`available` is False: each mode keeps its own library), so that a per-leg
entry added later cannot be read with the wrong leg's value; likewise a biped
whose parameters are not all shared by the legs.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from walktune.controller import gain_layout as GL
from walktune.controller.leg_state import leg_state
from walktune.model.symbolic import CONSTRAINTS, ROWS, joint_matrix
from walktune.plant.layout import GUARDS, NX, P
from walktune.plant.mode import FLAGS
from walktune.stability.coordinates import mirror

__all__ = ["FLAG_ORDER", "GUARD_ORDER", "P_ENTRIES", "P_ORDER", "STATE_ORDER", "MirroredLaneKernels", "available",
           "canonical", "mirror_flags", "mirror_p"]


def _swapped_names(names: tuple[str, ...]) -> list[int]:
    """The order of names whose '_r' and '_l' endings are swapped (toe_r <-> toe_l, n_heel_r <-> n_heel_l, ...)."""
    def other(n: str) -> str:
        return n[:-2] + {"_r": "_l", "_l": "_r"}[n[-2:]] if n[-2:] in ("_r", "_l") else n
    return [names.index(other(n)) for n in names]


#: q's mirror (9,): x, y, th stay, the legs' angles swap (`coordinates.mirror`)
_Q = [int(i) for i in mirror(np.arange(9.0), np.arange(9.0))[0]]
#: the 18-state's mirror: entry i of the mirrored state is entry STATE_ORDER[i] of the state
STATE_ORDER = np.array(_Q + [9 + i for i in _Q])
_CONSTRAINTS = _swapped_names(CONSTRAINTS)
_ROWS = _swapped_names(ROWS)
_E = joint_matrix()
#: the joints' order (u, omega: hip, knee, ankle of the right leg, then of the left) under the mirror: the columns
#: of E (eq. (1)) that the swapped rows give back
_JOINTS = [next(k for k in range(6) if np.array_equal(_E[_Q, j], _E[:, k])) for j in range(6)]
_LEGS = [1, 0]
#: the gain table (67,): the torso's entries, then each leg's states 1-4 (`walktune.controller.gain_layout`)
_GAINS = list(range(GL.N_TORSO)) + [GL.table_index(1 - leg, s, k) for leg in (0, 1) for s in GL.LEG_STATES
                                    for k in range(GL.N_LEG)]

#: how each entry of P maps under the mirror: the order within the entry (None: shared by both legs, unchanged)
P_ENTRIES: dict[str, list[int] | None] = {
    "act": _CONSTRAINTS, "slide": _CONSTRAINTS, "mon": _CONSTRAINTS, "fwd": _LEGS, "gains": _GAINS,
    "slope": None, "fx": None, "fy": None, "anchors": _CONSTRAINTS[:4], "baumgarte": None, "h_min": None,
    "blend_states": None,
    "err_M": [9 * _Q[i] + _Q[j] for i in range(9) for j in range(9)],  # M (9 x 9, row-major): rows and columns
    "err_A": [9 * _ROWS[i] + _Q[j] for i in range(10) for j in range(9)],  # A (10 x 9, ROWS x q)
    "profiled": None, "terrain": None,
    "u_max": _JOINTS, "w_noload": _JOINTS, "rotor": _JOINTS, "visc": _JOINTS, "coulomb": _JOINTS,
    "copper": _JOINTS, "u_hold": _JOINTS, "mu": None, "slip": _LEGS,
}
#: the guards (GUARDS order): per constraint, the fall heights (torso, right knee, left knee) and per leg
_GUARD_ENTRIES: dict[str, list[int]] = {
    "contact": _CONSTRAINTS, "slide_lo": _CONSTRAINTS, "slide_hi": _CONSTRAINTS, "fall": [0, 2, 1],
    "forward": _LEGS, "stick": _LEGS, "slip": _LEGS,
}


def _order(layout, entries: dict) -> np.ndarray | None:
    """The mirror of a layout's vector as an index array (entry i of the mirror is entry order[i]), or None when
    the layout has an entry `entries` does not classify."""
    if set(entries) != set(layout.names):
        return None
    out = np.arange(layout.size)
    for name, within in entries.items():
        s = layout.slice(name)
        if within is not None:
            if sorted(within) != list(range(s.stop - s.start)):
                raise ValueError(f"mirror of {layout.name}: the order of {name!r} is not a permutation of its entries")
            out[s] = s.start + np.asarray(within)
    return out


#: p's mirror (NP,), or None (a P entry not classified: no mirror)
P_ORDER = _order(P, P_ENTRIES)
#: the guards' mirror (NG,)
GUARD_ORDER = _order(GUARDS, _GUARD_ENTRIES)
#: the mode's flags' mirror (act, slide, mon, fwd; N_FLAGS,)
FLAG_ORDER = None if P_ORDER is None else P_ORDER[FLAGS] - FLAGS.start


#: the biped's parameters that describe both legs at once (Table I: one thigh, shank and foot; `BipedParams`)
_SHARED_PARAMS = frozenset({"L", "M", "g", "torso", "thigh", "shank", "foot", "foot_a", "foot_b", "foot_h"})


def available(biped=None) -> bool:
    """True when P and the guards are classified entry by entry (module docstring) and the biped's parameters
    (`walktune.model.params.BipedParams`) are all shared by the legs: the mirror can be used. A biped whose
    parameters have a field not in that list (a leg of its own) has no mirror."""
    if P_ORDER is None or GUARD_ORDER is None:
        return False
    return biped is None or {f.name for f in dataclasses.fields(biped.params)} <= _SHARED_PARAMS


def mirror_p(p) -> np.ndarray:
    """The mirror image Sp p of a parameter vector (NP,), or of its rows (NP, k) (module docstring)."""
    if P_ORDER is None:
        raise ValueError("mirror: P has entries without a mirror (walktune.stability.sensitivity.mirror.P_ENTRIES)")
    return np.asarray(p, float)[P_ORDER]


def mirror_flags(flags) -> np.ndarray:
    """The mode's flags (act, slide, mon, fwd; N_FLAGS,) of the mirror image (the legs swapped)."""
    if FLAG_ORDER is None:
        raise ValueError("mirror: P has entries without a mirror (walktune.stability.sensitivity.mirror.P_ENTRIES)")
    return np.asarray(flags, float)[FLAG_ORDER]


def _rank(flags: np.ndarray) -> tuple:
    """The order in which a mode and its mirror image are compared: the right leg's state (Fig. 3) minus the left
    leg's first (the stance leg on the right: the modes of the step after a right heel strike come first), then
    the flags."""
    f = [int(round(float(v))) for v in flags]
    act = sum(f[i] << i for i in range(6))
    fwd = f[18] | f[19] << 1
    return leg_state(act, 0, fwd) - leg_state(act, 1, fwd), tuple(f)


def canonical(flags) -> bool:
    """True when the mode of `flags` (N_FLAGS,) is evaluated by its own lane library: it is its own mirror image,
    or it comes before it (`_rank`: the right leg's state lower than the left's, as in the step after a right heel
    strike, else the flags); False: by its mirror image's (`MirroredLaneKernels`). Of a mode and its mirror image
    exactly one is canonical unless they are the same."""
    flags = np.asarray(flags, float)
    return _rank(flags) <= _rank(mirror_flags(flags))


_INV_STATE = np.argsort(STATE_ORDER)


class MirroredLaneKernels:
    """The lane kernels of a contact mode (`compiled.LaneKernels`' methods) evaluated by `kernels`, the lane
    kernels of its mirror image (module docstring): inputs mirrored, outputs un-mirrored. `flags`: the mirror
    image's flags (N_FLAGS,), which every call's mirrored p must carry (the library is specialized to them)."""

    def __init__(self, kernels, flags):
        if GUARD_ORDER is None or P_ORDER is None:
            raise ValueError("mirror: P or the guards have entries without a mirror")
        self._k = kernels
        self._flags = np.asarray(flags, float).copy()
        self._inv_guard = np.argsort(GUARD_ORDER)
        self.so = kernels.so

    def _p(self, p) -> np.ndarray:
        pm = mirror_p(p)
        if not np.array_equal(pm[FLAGS], self._flags):
            raise ValueError(f"mirrored lane kernels of {self.so.name}: called for another contact mode")
        return pm

    def replay(self, p, Xs: np.ndarray, H: np.ndarray, V: np.ndarray, W: np.ndarray,
               path: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """`LaneKernels.replay` of this mode: V (18, ncol) after the RK4 steps (with path, after every step)."""
        out, Vs = self._k.replay(self._p(p), np.asarray(Xs, float)[:, STATE_ORDER], H, np.asarray(V)[STATE_ORDER],
                                 np.asarray(W)[P_ORDER], path=path)
        return out[_INV_STATE], None if Vs is None else Vs[_INV_STATE]

    def event_tangent(self, x, p, V, W):
        """`LaneKernels.event_tangent` of this mode: (f (18,), g (NG,), dF (18, n), dG (NG, n))."""
        f, g, dF, dG = self._k.event_tangent(np.asarray(x, float)[STATE_ORDER], self._p(p),
                                             np.asarray(V)[STATE_ORDER], np.asarray(W)[P_ORDER])
        return f[_INV_STATE], g[self._inv_guard], dF[_INV_STATE], dG[self._inv_guard]

    def rk4_rate(self, x0, p, h: float) -> np.ndarray:
        """`LaneKernels.rk4_rate` of this mode (18,)."""
        return self._k.rk4_rate(np.asarray(x0, float)[STATE_ORDER], self._p(p), h)[_INV_STATE]

    def powers(self, p, Xs: np.ndarray, Vs: np.ndarray, W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`LaneKernels.powers` of this mode (the power is the same for both legs' order)."""
        return self._k.powers(self._p(p), np.asarray(Xs, float)[:, STATE_ORDER], np.asarray(Vs)[STATE_ORDER],
                              np.asarray(W)[P_ORDER])


assert NX == STATE_ORDER.size
