"""Choosing a consistent contact mode at an event (Moreau's unilateral
contacts read at the acceleration level, the paper's ref. [33]).

A mode (`walktune.plant.mode.Mode`) is the set of held constraints (bit mask, CONSTRAINTS order) and, in
`joints`, a subset of them held by the controller's equivalent control with
zero force ("sliding" on the constraint surface, Filippov). Given the
candidates (constraints on their surface with no separating velocity), a
mode is consistent when every held constraint pushes (force >= 0, locked
knees excepted), every sliding one has its blend alpha in [0, 1], and no
candidate left free would move into its surface (gap acceleration >= 0).
"""
from __future__ import annotations

from collections.abc import Iterator
from enum import StrEnum
from itertools import combinations

import numpy as np

from walktune.controller.leg_state import KNEE, knee_locked
from walktune.plant.layout import AUX, FORCE_ROWS
from walktune.plant.mode import Mode
from walktune.plant.mode import monitored as _monitored
from walktune.plant.variant import Sliding

__all__ = ["ACC_TOL", "ALPHA_TOL", "FORCE_TOL", "Preference", "candidate_modes", "violation"]

FORCE_TOL = 0.0     # N: a held constraint needs force >= -FORCE_TOL
ACC_TOL = 1e-7      # m/s^2 (rad/s^2): a free candidate needs gap acceleration >= -ACC_TOL
ALPHA_TOL = 1e-9


class Preference(StrEnum):
    """The order in which the candidate modes are tried (`candidate_modes`).

    contacts: larger held sets first, each plain before its sliding
    variants; natural: every mode without sliding constraints first (larger
    held sets first), then the sliding ones (fewer sliding constraints
    first): a contact is held by the controller with zero force only when
    no mode with natural contact forces is consistent."""

    CONTACTS = "contacts"
    NATURAL = "natural"


def _bits(mask: int) -> list[int]:
    return [i for i in range(6) if mask >> i & 1]


def _valid(act: int, cand: int, fwd: int) -> bool:
    """A knee at its stop may be left free only where it is not locked
    (states 2 and 3)."""
    for leg in (0, 1):
        kb = KNEE[leg]
        if cand >> kb & 1 and not act >> kb & 1:
            if knee_locked(act | 1 << kb, leg, fwd):
                return False
    return True


_CANDIDATES: dict[tuple[int, bool, int, Preference, int], tuple[Mode, ...]] = {}


def candidate_modes(cand: int, sliding: bool, max_sliding: int = 6, prefer: Preference = Preference.CONTACTS,
                    fwd: int = 0b11) -> Iterator[Mode]:
    """Modes to try, in order of preference (an iterator; the order is
    computed once per argument set, `_candidate_modes`); prefer: a
    `Preference` (its value, 'contacts' or 'natural', is accepted too)."""
    key = (int(cand), bool(sliding), int(max_sliding), Preference(prefer), int(fwd))
    modes = _CANDIDATES.get(key)
    if modes is None:
        modes = _CANDIDATES[key] = tuple(_candidate_modes(*key))
    return iter(modes)


def _candidate_modes(cand: int, sliding: bool, max_sliding: int = 6, prefer: Preference = Preference.CONTACTS,
                     fwd: int = 0b11) -> Iterator[Mode]:
    """Modes to try, in the order `prefer` (a `Preference`) says."""
    idx = _bits(cand)
    subsets = []
    for r in range(len(idx), -1, -1):
        for c in combinations(idx, r):
            m = sum(1 << i for i in c)
            if _valid(m, cand, fwd):
                subsets.append(m)

    def slides(m: int) -> Iterator[Mode]:
        held = [i for i in _bits(m) if i < 4 or not knee_locked(m, i - 4, fwd)]
        for k in range(1, min(len(held), max_sliding) + 1):
            for z in combinations(held, k):
                yield Mode(m, sum(1 << i for i in z), fwd)

    if prefer is Preference.CONTACTS:
        for m in subsets:
            yield Mode(m, 0, fwd)
            if sliding:
                yield from slides(m)
        return
    for m in subsets:
        yield Mode(m, 0, fwd)
    if sliding:
        for k in range(1, max_sliding + 1):
            for m in subsets:
                for mode in slides(m):
                    if bin(mode.slide).count("1") == k:
                        yield mode


_FORCE_IDX = np.arange(AUX.slice("lam").start, AUX.slice("lam").stop)[list(FORCE_ROWS)]
_GDD, _ALPHA, _NU = AUX.slice("gdd"), AUX.slice("alpha"), AUX.slice("nu")


def violation(mode: Mode, cand: int, aux: np.ndarray, resolution: Sliding = Sliding.QP) -> float:
    """How far a mode is from consistent (0 when consistent).

    The terms are weighed by what they would do to the physics: a held
    contact that pulls (N, x 1e-3) or a free candidate that moves into its
    surface (m/s^2) are heavy; a blend alpha outside [0, 1] is light
    (x 0.1): the sliding constraint still has zero force and stays on its
    surface, only the controller extrapolates its blend. With the 'qp'
    resolution a sliding constraint needs a multiplier nu >= 0 (the
    zero-force condition binds) and a release force >= 0 (the controller
    without it would push it into its surface). resolution: `Sliding.QP` or
    `Sliding.BLEND`."""
    plan = _PLANS.get((mode.act, mode.slide, mode.fwd, cand, resolution))
    if plan is None:
        plan = _PLANS[(mode.act, mode.slide, mode.fwd, cand, resolution)] = _plan(mode, cand, resolution)
    idx, terms = plan
    if not terms:
        return 0.0
    a = aux[idx].tolist()  # the entries the terms read, as Python floats (the same doubles): cheap to index
    v = 0.0
    for term, j, k in terms:
        if term == _QP_TERM:
            v += max(0.0, -a[j] - ALPHA_TOL) + 1e-3 * max(0.0, -a[k] - FORCE_TOL)
        elif term == _BLEND_TERM:
            v += 0.1 * max(0.0, -a[j] - ALPHA_TOL, a[j] - 1 - ALPHA_TOL)
        elif term == _FORCE_TERM:
            v += max(0.0, (-a[j] - FORCE_TOL) * 1e-3)
        else:
            v += max(0.0, -a[j] - ACC_TOL)
    return v


#: the terms of `violation`: a sliding constraint under 'qp' (nu, alpha), under 'blend' (alpha), a held
#: watched constraint (its force), a free candidate (its gap acceleration)
_QP_TERM, _BLEND_TERM, _FORCE_TERM, _GAP_TERM = range(4)
_Plan = tuple[np.ndarray, tuple[tuple[int, int, int], ...]]
_PLANS: dict[tuple[int, int, int, int, str], _Plan] = {}


def _plan(mode: Mode, cand: int, resolution: Sliding) -> _Plan:
    """The terms of `violation` for a mode and candidate set, in constraint order (cached per mode,
    candidates and resolution; the constraints that add nothing are left out): the aux indices they
    read, and per term (kind, position, position) among those."""
    mon = _monitored(mode.act, mode.fwd)
    read: list[int] = []
    terms = []
    for i in range(6):
        held = mode.act >> i & 1
        sl = mode.slide >> i & 1
        if held and sl and resolution == Sliding.QP:
            read += [_NU.start + i, _ALPHA.start + i]
            terms.append((_QP_TERM, len(read) - 2, len(read) - 1))
        elif held and sl:
            read.append(_ALPHA.start + i)
            terms.append((_BLEND_TERM, len(read) - 1, 0))
        elif held and mon[i]:
            read.append(int(_FORCE_IDX[i]))
            terms.append((_FORCE_TERM, len(read) - 1, 0))
        elif not held and cand >> i & 1:
            read.append(_GDD.start + i)
            terms.append((_GAP_TERM, len(read) - 1, 0))
    return np.array(read, dtype=np.intp), tuple(terms)
