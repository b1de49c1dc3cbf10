"""Whether a trial mode of the mode selection is consistent, without the value of its violation.

`walktune.sim.reset.select_mode` returns early at the first consistent trial
mode (violation 0): there, only whether the violation is 0 matters, not how
large it is. The violation (`walktune.sim.modes.violation`, plus with a
finite friction coefficient `walktune.sim.friction.friction_violation`) is
a sum of terms that are each 0 or positive (each a max(0, .), some weighed
by a positive factor), so it is 0 exactly when every term is 0: when no
term is positive. `consistent` evaluates the same terms with the same
operations (so a weighed term that rounds to 0 counts as 0, as in the sum)
and stops at the first positive one: the same answer as `violation(...) +
friction_violation(...) == 0.0` for a finite aux (the selection tests a
trial's aux for finiteness first), from one read of the aux entries the
terms need, from one table per mode, candidate set and resolution.
"""
from __future__ import annotations

import math

import numpy as np

from walktune.plant.layout import AUX, FORCE_ROWS
from walktune.plant.mode import Mode
from walktune.plant.mode import monitored as _monitored
from walktune.plant.variant import Sliding
from walktune.sim.friction import SLIP_VEL_TOL
from walktune.sim.modes import ACC_TOL, ALPHA_TOL, FORCE_TOL

__all__ = ["consistent"]

_FORCE_IDX = np.arange(AUX.slice("lam").start, AUX.slice("lam").stop)[list(FORCE_ROWS)]
_GDD, _ALPHA, _NU, _LAM = AUX.slice("gdd"), AUX.slice("alpha"), AUX.slice("nu"), AUX.slice("lam")
_VT, _FT, _AT = AUX.slice("v_t"), AUX.slice("f_t"), AUX.slice("a_t")

#: the terms: `violation`'s (a sliding constraint under 'qp', under 'blend', a watched held constraint's
#: force, a free candidate's gap acceleration), then `friction_violation`'s per foot on the ground (sticking,
#: slipping: from rest or moving, the test chosen at run time by its velocity)
_QP, _BLEND, _FORCE, _GAP, _STICK, _SLIP = range(6)
_Plan = tuple[np.ndarray, tuple[tuple[int, ...], ...]]
_PLANS: dict[tuple[Mode, int, Sliding, bool], _Plan] = {}


def consistent(mode: Mode, cand: int, aux: np.ndarray, stuck: np.ndarray, *, resolution: Sliding,
               friction: float) -> bool:
    """Whether trial `mode` has violation 0 at the state of aux (NAUX,, finite): `violation(mode, cand, aux,
    resolution)` plus, with a finite friction coefficient, `friction_violation(mode, aux, friction, stuck)`
    (stuck: the aux of the mode's contact set with every foot sticking) is 0 (module docstring)."""
    fric = math.isfinite(friction)
    key = (mode, cand, resolution, fric)
    plan = _PLANS.get(key)
    if plan is None:
        plan = _PLANS[key] = _plan(mode, cand, resolution, fric)
    idx, terms = plan
    if not terms:
        return True
    a = aux[idx].tolist()  # (Python floats: the same doubles as the array's)
    for term in terms:
        kind = term[0]
        if kind == _QP:  # (modes.violation: max(0, -nu - ALPHA_TOL) + 1e-3 max(0, -alpha - FORCE_TOL))
            if -a[term[1]] - ALPHA_TOL > 0.0 or 1e-3 * max(0.0, -a[term[2]] - FORCE_TOL) > 0.0:
                return False
        elif kind == _BLEND:
            j = term[1]
            if 0.1 * max(0.0, -a[j] - ALPHA_TOL, a[j] - 1 - ALPHA_TOL) > 0.0:
                return False
        elif kind == _FORCE:
            if (-a[term[1]] - FORCE_TOL) * 1e-3 > 0.0:
                return False
        elif kind == _GAP:
            if -a[term[1]] - ACC_TOL > 0.0:
                return False
        else:  # a foot on the ground (friction.friction_violation): (kind, s, vt, ft, at, foot, *held)
            _, s, vt_at, ft_at, at_at, foot, *held = term
            vt = a[vt_at]
            if kind == _STICK:
                fn = 0
                for j in held:
                    fn += a[j]
                if abs(vt) - SLIP_VEL_TOL > 0.0 or 1e-3 * max(0.0, abs(a[ft_at]) - friction * fn - FORCE_TOL) > 0.0:
                    return False
            elif abs(vt) <= SLIP_VEL_TOL:
                if -s * (a[at_at] - float(stuck[_AT.start + foot])) - ACC_TOL > 0.0:
                    return False
            elif -s * vt > 0.0:
                return False
    return True


def _plan(mode: Mode, cand: int, resolution: Sliding, fric: bool) -> _Plan:
    """The terms of `consistent` for a mode, candidate set and resolution, with or without friction: the
    aux indices they read, and per term its kind and its positions among those (as `walktune.sim.modes`'
    and `walktune.sim.friction`'s own tables, which leave out the terms that add nothing)."""
    mon = _monitored(mode.act, mode.fwd)
    read: list[int] = []
    terms: list[tuple[int, ...]] = []

    def at(i: int) -> int:
        read.append(int(i))
        return len(read) - 1

    for i in range(6):
        held, sl = mode.act >> i & 1, mode.slide >> i & 1
        if held and sl and resolution == Sliding.QP:
            terms.append((_QP, at(_NU.start + i), at(_ALPHA.start + i)))
        elif held and sl:
            terms.append((_BLEND, at(_ALPHA.start + i)))
        elif held and mon[i]:
            terms.append((_FORCE, at(_FORCE_IDX[i])))
        elif not held and cand >> i & 1:
            terms.append((_GAP, at(_GDD.start + i)))
    if fric:
        for foot in (0, 1):
            if not mode.act >> 2 * foot & 0b11:
                continue
            s = mode.slip[foot]
            pts = [at(_LAM.start + 2 * foot + k) for k in (0, 1) if mode.act >> (2 * foot + k) & 1]
            terms.append((_STICK if s == 0 else _SLIP, s, at(_VT.start + foot), at(_FT.start + foot),
                          at(_AT.start + foot), foot, *pts))
    return np.array(read, dtype=np.intp), tuple(terms)
