"""The guards of the hybrid simulator (witness functions), and the Python
reference of the compiled driver's event location (`locate`).

Sign convention (as Drake's compass-gait foot-collision witness): every
guard g_i (laid out in `walktune.plant.layout.GUARDS`) is >= 0 while the
current mode may go on, and an event fires where g_i < -thr_i:
- a free constraint: its gap (m; rad for a knee short of its stop), which
  goes negative when the point would pass through its surface (an arrival);
- a held, watched constraint: its force (N; N m at a knee stop), negative
  when the ground (or the stop) would have to pull (a liftoff);
- a sliding constraint: its blend alpha and 1 - alpha ('blend'), or its KKT
  multiplier and release force ('qp');
- the fall guards (torso CoM height - h_min, knee heights);
- the forward guards of a free leg with its knee at the stop (state 3 <-> 4);
- with Coulomb friction: a sticking foot's margin mu F_n - |F_t| (N), a
  slipping foot's slip speed s v_t (m/s).
Thresholds: `THR_FORCE` (N) on held constraints' forces, `THR_GAP` elsewhere.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from walktune.plant.layout import FALL_REASONS, GUARDS

__all__ = ["THR_FORCE", "THR_GAP", "fall_reason", "is_arrival", "locate", "thresholds", "violated"]

#: threshold on a held constraint's force, N (N m)
THR_FORCE = 1e-6
#: threshold on gaps (m, rad), blends and the other guards
THR_GAP = 1e-9

_CONTACT = GUARDS.slice("contact")
_FALL = GUARDS.slice("fall")
_STICK = GUARDS.slice("stick")


def thresholds(act: int) -> np.ndarray:
    """Thresholds (NG,) of the guards in a mode whose held set is `act`
    (bit mask, CONSTRAINTS order): force thresholds on held constraints."""
    thr = np.full(GUARDS.size, THR_GAP)
    thr[_CONTACT] = [THR_FORCE if act >> i & 1 else THR_GAP for i in range(6)]
    thr[_STICK] = THR_FORCE  # a sticking foot's friction margin mu F_n - |F_t|, N
    return thr


def violated(g: np.ndarray, thr: np.ndarray, armed: np.ndarray | None = None) -> list[int]:
    """Indices of the guards below minus their threshold (armed ones only)."""
    bad = g < -thr
    if armed is not None:
        bad &= armed
    return [int(i) for i in np.flatnonzero(bad)]


def is_arrival(i: int, act: int) -> bool:
    """Guard i is the gap of a constraint free in `act`: crossing it is an arrival (an impact)."""
    return _CONTACT.start <= i < _CONTACT.stop and not act >> (i - _CONTACT.start) & 1


def fall_reason(viol: Sequence[int]) -> str | None:
    """What the first violated fall guard means, or None when no fall guard is violated."""
    falls = [i for i in viol if _FALL.start <= i < _FALL.stop]
    return FALL_REASONS[min(falls) - _FALL.start] if falls else None


def locate(advance: Callable[[float], np.ndarray], guards_at: Callable[[np.ndarray], np.ndarray],
           x0: np.ndarray, h0: float, viol: Sequence[int], thr: np.ndarray, act: int,
           tol: float = 1e-11) -> tuple[float, np.ndarray, int]:
    """The earliest crossing of a violated guard's threshold in (0, h0].

    The compiled driver locates every event with the same iteration in C
    (`walktune/codegen/driver_locate.h`'s locate, on the dense output of its
    Dormand-Prince step or on RK4 steps of tau); this is its reference,
    which tests/test_sim_fixed_steps.py compares it with.

    advance(tau) -> state (18,) after a step tau from x0; guards_at(x) ->
    guards (NG,) in the current mode. Illinois' regula falsi on the step
    length, to `tol` s. Returns (tau, x, i): the time into the step, the
    state, and the guard that fired: just before the crossing when that
    guard is a gap (an arrival: the impact then applies at the surface),
    just after it for a force or blend guard (so that the new mode sees its
    sign change).
    """
    viol = list(viol)

    def phi(tau: float) -> tuple[float, int, np.ndarray]:
        xt = advance(tau)
        g = guards_at(xt)
        vals = [(g[i] + thr[i]) / thr[i] for i in viol]
        j = int(np.argmin(vals))
        return vals[j], viol[j], xt

    lo, hi = 0.0, h0
    flo, xlo = 1.0, x0
    fhi, ihi, xhi = phi(hi)
    if fhi > 0:  # not violated at the end of the step after all
        return hi, xhi, ihi
    side = 0
    for _ in range(60):
        if hi - lo < tol:
            break
        tau = hi - fhi * (hi - lo) / (fhi - flo) if fhi != flo else 0.5 * (lo + hi)
        if not (lo < tau < hi):
            tau = 0.5 * (lo + hi)
        f, i, xt = phi(tau)
        if f > 0:
            lo, flo, xlo = tau, f, xt
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi, fhi, ihi, xhi = tau, f, i, xt
            if side == 1:
                flo *= 0.5
            side = 1
    return (lo, xlo, ihi) if is_arrival(ihi, act) else (hi, xhi, ihi)
