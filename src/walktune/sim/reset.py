"""The reset of the hybrid simulator: impacts, mode selection, event kinds.

At an event: plastic impacts of eq. (5) for the constraints that arrived
(touch-downs, knee-stop arrivals), then a consistent contact mode for the
post-impact state (`walktune.sim.modes`: Moreau's contacts at the
acceleration level), and the event's kind.
"""
from __future__ import annotations

import logging
import math
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import overload

import numpy as np

from walktune.contact.constraints import active_rows
from walktune.contact.impact import impact
from walktune.contact.impact_friction import friction_impact
from walktune.controller.leg_state import knee_locked
from walktune.model.biped import Biped
from walktune.model.symbolic import CONSTRAINTS
from walktune.plant.mode import Mode
from walktune.plant.variant import Sliding
from walktune.sim.consistent import consistent
from walktune.sim.friction import friction_violation, slip_options
from walktune.sim.modes import Preference, candidate_modes, violation
from walktune.sim.screen import ReleaseScreen

__all__ = ["IMPULSE_MIN", "Selection", "apply_impacts", "candidates", "event_kind", "forward_legs",
           "impact_friction_ratio", "select_mode"]

log = logging.getLogger(__name__)


def candidates(gap: np.ndarray, gap_rate: np.ndarray, *, touch_gap: float, touch_vel: float) -> int:
    """Bit mask of the constraints that may be held: on their surface
    (gap (6,) <= touch_gap, m or rad) and not separating (gap_rate (6,) <=
    touch_vel, m/s or rad/s); CONSTRAINTS order (aux entries "gap", "gap_rate")."""
    g, r = np.asarray(gap).tolist(), np.asarray(gap_rate).tolist()  # (Python floats: the same doubles)
    return sum(1 << i for i in range(6) if g[i] <= touch_gap and r[i] <= touch_vel)


def forward_legs(ahead: np.ndarray) -> int:
    """Bit mask of the legs (bit 0 right, 1 left) whose ankle is ahead of the
    hip along the ground: ahead (2,), m (aux entry "ahead")."""
    a = np.asarray(ahead).tolist()
    return sum(1 << leg for leg in (0, 1) if a[leg] > 0)


class Selection:
    """The outcome of a mode selection: mode, and whether it was consistent."""

    __slots__ = ("consistent", "guards", "mode", "violation")

    def __init__(self, mode: Mode | None, consistent: bool, violation: float, guards: np.ndarray | None = None):
        self.mode, self.consistent, self.violation = mode, consistent, violation
        #: the guards (NG,) at x in that mode, as `evaluate` returned them
        self.guards = guards


def select_mode(evaluate: Callable[[np.ndarray, Mode], tuple[np.ndarray, np.ndarray]], x: np.ndarray,
                cand: int, fwd: int, *, sliding: bool, max_sliding: int, prefer: Preference,
                resolution: Sliding, friction: float = math.inf, screen: bool = True) -> Selection:
    """A consistent mode for state x: the first consistent one of
    `candidate_modes` with at most `max_sliding` sliding constraints; if none
    exists, the least-violating mode with up to `max_sliding + 1`
    (consistent=False). mode is None when no mode could be evaluated.
    friction: the feet's Coulomb coefficient; finite: each contact mode is
    tried with the feet's slip signs of `walktune.sim.friction.slip_options`
    (sticking first), and a consistent one also satisfies
    `walktune.sim.friction.friction_violation`.

    screen: with sliding constraints under the 'qp' resolution, look for
    the first consistent mode first without evaluating the trial modes that
    the release forces already evaluated rule out (`walktune.sim.screen`)
    nor those with more than `max_sliding` sliding constraints (never
    taken as consistent); only if none is found, the full pass (on the
    evaluations made so far, and the others): the same selection, with
    fewer evaluations.

    evaluate(x, mode) -> (guards, aux) in that mode.
    """
    modes = candidate_modes(cand, sliding=sliding, max_sliding=max_sliding + 1, prefer=prefer, fwd=fwd)
    if not (screen and sliding and resolution is Sliding.QP):
        return _select(evaluate, x, modes, cand, max_sliding=max_sliding, resolution=resolution, friction=friction)
    done: dict[Mode, tuple[np.ndarray, np.ndarray]] = {}

    def kept(x: np.ndarray, mode: Mode) -> tuple[np.ndarray, np.ndarray]:
        out = done[mode] = evaluate(x, mode)
        return out

    first = _first_consistent(kept, x, modes, cand, ReleaseScreen(), max_sliding=max_sliding,
                              resolution=resolution, friction=friction)
    if first is not None:
        return first

    def again(x: np.ndarray, mode: Mode) -> tuple[np.ndarray, np.ndarray]:
        out = done.get(mode)
        return evaluate(x, mode) if out is None else out

    modes = candidate_modes(cand, sliding=sliding, max_sliding=max_sliding + 1, prefer=prefer, fwd=fwd)
    return _select(again, x, modes, cand, max_sliding=max_sliding, resolution=resolution, friction=friction)


def _select(evaluate: Callable[[np.ndarray, Mode], tuple[np.ndarray, np.ndarray]], x: np.ndarray,
            modes: Iterator[Mode], cand: int, *, max_sliding: int, resolution: Sliding, friction: float) -> Selection:
    """`select_mode` over every trial mode of `modes` (its order), unscreened."""
    best, best_v, best_g = None, math.inf, None
    fric = math.isfinite(friction)
    # (np.add.reduce: what ndarray.sum calls, without its Python wrapper: the same sum, at every trial mode)
    total = np.add.reduce
    for base in modes:
        g, aux = evaluate(x, base)
        if not math.isfinite(total(aux)):
            continue
        stuck = aux
        tries: Iterable[tuple[Mode, np.ndarray, np.ndarray]] = [(base, g, aux)]
        if fric:
            tries = _slip_tries(evaluate, x, base, g, aux)
        for mode, g, aux in tries:
            if aux is not stuck and not math.isfinite(total(aux)):  # (base's own aux: checked above)
                continue
            v = _violation(mode, cand, aux, stuck, resolution=resolution, friction=friction)
            if v == 0.0 and mode.slide.bit_count() <= max_sliding:
                return Selection(mode, True, 0.0, g)
            if v < best_v:
                best, best_v, best_g = mode, v, g
    return Selection(best, best is not None and best_v == 0.0, best_v, best_g)


def _first_consistent(evaluate: Callable[[np.ndarray, Mode], tuple[np.ndarray, np.ndarray]], x: np.ndarray,
                      modes: Iterator[Mode], cand: int, screen: ReleaseScreen, *, max_sliding: int,
                      resolution: Sliding, friction: float) -> Selection | None:
    """The selection `_select` returns at its first consistent mode, or None where it has none: the same trial
    modes in the same order, less those `screen` rules out (proved inconsistent) and those with more than
    max_sliding sliding constraints (which `_select` never returns early)."""
    fric = math.isfinite(friction)
    total = np.add.reduce
    for base in modes:
        if base.slide.bit_count() > max_sliding or screen.rules_out_group(base, fric):
            continue
        g, aux = evaluate(x, base)
        if not math.isfinite(total(aux)):
            continue
        screen.note(base, aux)
        if not fric:
            if not screen.rules_out(base) and consistent(base, cand, aux, aux, resolution=resolution,
                                                         friction=friction):
                return Selection(base, True, 0.0, g)
            continue
        # (`_slip_tries` with the screen's skip, written out: one generator less per trial mode)
        for mode in slip_options(base, aux):
            if screen.rules_out(mode):
                continue
            if mode.slip == base.slip:  # (base's own aux: checked and noted above)
                gm, am = g, aux
            else:
                gm, am = evaluate(x, mode)
                if not math.isfinite(total(am)):
                    continue
                screen.note(mode, am)
            if consistent(mode, cand, am, aux, resolution=resolution, friction=friction):  # (_violation == 0)
                return Selection(mode, True, 0.0, gm)
    return None


def _violation(mode: Mode, cand: int, aux: np.ndarray, stuck: np.ndarray, *, resolution: Sliding,
               friction: float) -> float:
    """A trial mode's violation of `select_mode`'s tests: `violation`'s, plus with a finite friction
    coefficient `friction_violation`'s (stuck: the aux of the mode's contact set without slip)."""
    v = violation(mode, cand, aux, resolution)
    if math.isfinite(friction):
        v += friction_violation(mode, aux, friction, stuck)
    return v


def _slip_tries(evaluate: Callable[[np.ndarray, Mode], tuple[np.ndarray, np.ndarray]], x: np.ndarray, base: Mode,
                g: np.ndarray, aux: np.ndarray, *,
                skip: Callable[[Mode], bool] | None = None) -> Iterator[tuple[Mode, np.ndarray, np.ndarray]]:
    """(mode, guards, aux) of `base`'s contact set with each of the feet's slip signs of `slip_options`, in its
    order, evaluated one at a time as `select_mode` asks for them (it stops at the first consistent one: the
    same choice as evaluating them all, without the evaluations after it); g, aux: base's own; skip: the
    options not to try (not evaluated)."""
    for m in slip_options(base, aux):
        if skip is not None and skip(m):
            continue
        yield (m, g, aux) if m.slip == base.slip else (m, *evaluate(x, m))  # (the options differ in slip only)


@overload
def apply_impacts(biped: Biped, mode: Mode, x: np.ndarray, arrivals: Sequence[int], slope: float,
                  model: tuple[np.ndarray, np.ndarray] | None = None, *, friction: None = None) -> np.ndarray: ...
@overload
def apply_impacts(biped: Biped, mode: Mode, x: np.ndarray, arrivals: Sequence[int], slope: float,
                  model: tuple[np.ndarray, np.ndarray] | None = None, *,
                  friction: float) -> tuple[np.ndarray, float, bool]: ...
def apply_impacts(biped: Biped, mode: Mode, x: np.ndarray, arrivals: Sequence[int], slope: float,
                  model: tuple[np.ndarray, np.ndarray] | None = None, *,
                  friction: float | None = None) -> np.ndarray | tuple[np.ndarray, float, bool]:
    """Eq. (5) at the arrival of constraints `arrivals` (indices) in mode
    `mode`: the post-impact state (18,), the configuration unchanged.
    model: (M, A) at x if already known (`walktune.contact.impact`).

    friction: None: the state alone. Else the feet's Coulomb coefficient mu,
    and the result is (the post-impact state, the impact's friction ratio
    (`impact_friction_ratio`), whether a consistent outcome existed): with
    mu infinite eq. (5) itself (always consistent); finite, eq. (5) with the
    friction cone (`walktune.contact.impact_friction`: a foot whose no-slip
    impulse would leave the cone slides; the ratio is then at most mu when
    consistent, and when no combination of sticking and sliding feet is
    consistent the least-violating one is taken)."""
    q, qd = x[:9], x[9:]
    names = [CONSTRAINTS[i] for i in range(6) if mode.act >> i & 1 or i in arrivals]
    locked = [CONSTRAINTS[4 + leg] for leg in (0, 1) if knee_locked(mode.act, leg, mode.fwd)]
    if friction is not None and math.isfinite(friction):
        out = friction_impact(biped, q, qd, names, slope, locked=locked, mu=friction, model=model)
        # (impact_friction_ratio reads the feet's rows 0-7 only: the knees' rows at the end do not count)
        return np.concatenate((q, out.v)), impact_friction_ratio(out.rows, out.impulses), out.consistent
    v, lam = impact(biped, q, qd, names, slope, locked=locked, model=model, return_impulse=True)
    state = np.concatenate((q, v))
    if friction is None:
        return state
    uni, slip = active_rows([a for a in names if a not in locked])
    return state, impact_friction_ratio(uni + slip, lam), True


#: N s: a foot whose normal impulse is below this does not count in `impact_friction_ratio`
IMPULSE_MIN = 0.01


def impact_friction_ratio(rows: Sequence[int], impulses: np.ndarray) -> float:
    """The largest |tangential| / normal impulse of a foot in one impact of
    eq. (5) (rows: ROWS indices of the impulses' first entries, as
    `walktune.contact.impact` returns them: unilateral rows, then no-slip
    rows; a foot's impulses are summed over its toe and heel); NaN when no
    foot took a normal impulse of IMPULSE_MIN or more. The least friction
    coefficient under which the impact's impulse lies inside the cone."""
    best = math.nan
    lam = dict(zip(rows, np.asarray(impulses, float)))
    for foot in (0, 1):
        pn = sum(lam.get(2 * foot + k, 0.0) for k in (0, 1))
        pt = sum(lam.get(4 + 2 * foot + k, 0.0) for k in (0, 1))
        if pn >= IMPULSE_MIN:
            r = abs(pt) / pn
            best = r if math.isnan(best) or r > best else best
    return best


def event_kind(old: Mode, new: Mode, arrivals: Sequence[int]) -> tuple[str, str]:
    """(kind, detail) of an event from mode `old` to mode `new` with the
    constraints `arrivals` landing: 'knee_stop' (only knees arrive),
    'strike' (a point of a foot in flight lands), 'touchdown' (another point
    of a foot on the ground lands), 'liftoff' (a held constraint is left),
    'forward' (a leg's forward flag changes), 'slip' / 'stick' (a foot
    starts / stops slipping, Coulomb friction), else 'mode'."""
    if arrivals:
        detail = ",".join(CONSTRAINTS[i] for i in arrivals)
        if all(i >= 4 for i in arrivals):
            return "knee_stop", detail
        foot_air = any(i < 4 and not (old.act >> (0 if i < 2 else 2) & 0b11) for i in arrivals)
        return ("strike" if foot_air else "touchdown"), detail
    lost = [CONSTRAINTS[i] for i in range(6) if old.act >> i & 1 and not new.act >> i & 1]
    if lost:
        return "liftoff", ",".join(lost)
    if new.slip != old.slip:
        feet = [("right", "left")[k] + f" s={new.slip[k]:+d}" for k in (0, 1) if new.slip[k] != old.slip[k]]
        kind = "slip" if any(new.slip[k] and new.slip[k] != old.slip[k] for k in (0, 1)) else "stick"
        return kind, ",".join(feet)
    if new.fwd != old.fwd:
        return "forward", f"fwd={new.fwd:02b}"
    return "mode", f"act={new.act:06b} slide={new.slide:06b}"
