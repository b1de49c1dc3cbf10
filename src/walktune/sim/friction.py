"""Coulomb friction in the mode selection: which feet stick and which slip.

With a finite friction coefficient mu a mode (`walktune.plant.mode.Mode`)
also gives each foot on the ground a slip sign s (0 sticking, +1 / -1
slipping along the ground tangent; the plant: `walktune.plant.friction`).
At an event the simulator tries, for each contact mode of
`walktune.sim.modes.candidate_modes`, the feet's slip signs `slip_options`
allows, and takes the first consistent one (`friction_violation` = 0):

- a foot moving along the ground (|v_t| > `SLIP_VEL_TOL`) keeps slipping
  the way it moves (s = sign(v_t));
- a foot at rest sticks when its force lies in the cone |F_t| <= mu F_n,
  else it slips; a slip from rest with sign s is consistent when the foot
  then accelerates that way relative to its stuck acceleration
  (s (a_t - a_t,stuck) >= 0: a stuck foot's a_t is the Baumgarte term that
  holds its drift, about 1e-5 m/s^2, which a slip starting on the cone's
  boundary inherits), first tried with s = -sign(F_t) (the friction force
  -mu s F_n continues the no-slip force).

So a sticking foot slips where its guard mu F_n - |F_t| crosses zero, and a
slipping foot sticks again where its guard s v_t crosses zero if the stuck
force is in the cone (else it slips back the other way).
"""
from __future__ import annotations

import math
from itertools import product

import numpy as np

from walktune.plant.layout import AUX
from walktune.plant.mode import Mode
from walktune.sim.modes import ACC_TOL, FORCE_TOL

__all__ = ["SLIP_VEL_TOL", "friction_violation", "slip_options"]

#: m/s: a foot slower than this along the ground is at rest (it may stick)
SLIP_VEL_TOL = 1e-6

_LAM, _FT, _VT, _AT = AUX.slice("lam"), AUX.slice("f_t"), AUX.slice("v_t"), AUX.slice("a_t")


def _on(act: int, foot: int) -> bool:
    return bool(act >> 2 * foot & 0b11)


def _sign(v: float) -> int:
    return 1 if v >= 0 else -1


def slip_options(mode: Mode, aux: np.ndarray) -> list[Mode]:
    """The modes to try for `mode`'s contact set with the feet's slip signs,
    in order of preference (all sticking first), from the aux (NAUX,) of
    that contact set with every foot sticking."""
    vt, ft = aux[_VT].tolist(), aux[_FT].tolist()
    per_foot: list[tuple[int, ...]] = []
    for foot in (0, 1):
        if not _on(mode.act, foot):
            per_foot.append((0,))
        elif abs(vt[foot]) > SLIP_VEL_TOL:
            per_foot.append((_sign(vt[foot]),))
        else:
            s = -_sign(ft[foot])
            per_foot.append((0, s, -s))
    key = (mode, per_foot[0], per_foot[1])
    modes = _OPTIONS.get(key)
    if modes is None:  # (cached per mode and the feet's choices: the same modes every time)
        modes = _OPTIONS[key] = tuple(mode.with_slip((c[0], c[1])) for c in product(*per_foot))
    return list(modes)


_OPTIONS: dict[tuple[Mode, tuple[int, ...], tuple[int, ...]], tuple[Mode, ...]] = {}


def friction_violation(mode: Mode, aux: np.ndarray, mu: float, stuck: np.ndarray | None = None) -> float:
    """How far the feet's slip signs of `mode` are from consistent at the
    state of aux (NAUX,, evaluated in that mode); 0 when consistent. A
    sticking foot outside its cone (N, x 1e-3, as a pulling contact in
    `walktune.sim.modes.violation`) or moving (m/s), a slipping foot
    against its motion (m/s) or, at rest, accelerating against its sign
    (m/s^2) relative to its acceleration in the same contact set with
    every foot sticking (stuck: that set's aux; None: relative to 0)."""
    # Python floats (the same doubles as the array's): cheaper to index than numpy scalars, at every trial mode
    plan = _FEET.get((mode.act, mode.slip))
    if plan is None:
        plan = _FEET[(mode.act, mode.slip)] = _feet(mode)
    idx, feet = plan
    a = aux[idx].tolist()  # the entries the terms read
    at0 = None if stuck is None else stuck[_AT].tolist()
    v = 0.0
    for foot, s, held, vt_at, ft_at, at_at in feet:
        fn = 0
        for j in held:
            fn += a[j]
        vt = a[vt_at]
        if s == 0:
            v += max(0.0, abs(vt) - SLIP_VEL_TOL) + 1e-3 * max(0.0, abs(a[ft_at]) - mu * fn - FORCE_TOL)
        elif abs(vt) <= SLIP_VEL_TOL:
            v += max(0.0, -s * (a[at_at] - (0.0 if at0 is None else at0[foot])) - ACC_TOL)
        else:
            v += max(0.0, -s * vt)
    return float(v) if math.isfinite(v) else math.inf


_Feet = tuple[np.ndarray, tuple[tuple[int, int, tuple[int, ...], int, int, int], ...]]
_FEET: dict[tuple[int, tuple[int, int]], _Feet] = {}


def _feet(mode: Mode) -> _Feet:
    """The terms of `friction_violation` for a mode (cached per held set and slip signs): the aux
    indices they read, and per foot on the ground (foot, its slip sign, the positions among those of its
    held points' normal forces, of its v_t, f_t and a_t)."""
    read: list[int] = []
    feet = []
    for foot in (0, 1):
        if not _on(mode.act, foot):
            continue
        held = [_LAM.start + 2 * foot + k for k in (0, 1) if mode.act >> (2 * foot + k) & 1]
        base = len(read)
        read += held + [_VT.start + foot, _FT.start + foot, _AT.start + foot]
        n = len(held)
        feet.append((foot, mode.slip[foot], tuple(range(base, base + n)), base + n, base + n + 1, base + n + 2))
    return np.array(read, dtype=np.intp), tuple(feet)
