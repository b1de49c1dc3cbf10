"""One stride's mode sequence, read off the converged simulated gait.

A stride runs from a right heel strike (just after its impact) to the next
one (just before its impact). It is a list of phases; each phase has a fixed
contact mode (the simulator's own choice at its start, `walktune.sim.select.select_mode`),
a duration and the event that ends it. Events at the end of a phase:
'strike', 'touchdown', 'knee_stop' (an arrival: a gap guard reaches 0, then
the plastic impact of eq. (5)), 'liftoff', 'forward', 'mode' (a force, a
sliding or a forward guard reaches 0; no impact).

A 'forward' event need not be a forward guard's zero. The simulator reads
the legs' forward flags afresh at every event (`walktune.sim.reset`) and
names the event 'forward' whenever they differ from before, whichever guard
fired. A flag changes the dynamics only for a leg whose foot is free with
its knee at the stop (state 3 or 4, `walktune.controller.leg_state`; the
forward guard watches exactly those legs); elsewhere a leg crosses its hip
without an event, and the next event (a sliding constraint starting or
ending) reports the new flag. So a 'forward' phase may end at any force,
sliding or forward guard (`_guard_candidates`), and the mode sequence
compares only the flags that act (`effective_fwd`).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass
from itertools import pairwise

from typing import Any

import numpy as np

from walktune.controller.leg_state import knee_locked, leg_state
from walktune.errors import WalktuneError
from walktune.model.symbolic import CONSTRAINTS
from walktune.plant.mode import Mode
from walktune.sim.select import select_mode
from walktune.plant.layout import GUARDS
from walktune.sim.simulator import simulate

__all__ = ["Phase", "StartGaitError", "Stride", "effective_fwd", "read_stride", "signature_of", "stride_of"]

#: events whose reset is the impact of eq. (5)
IMPACT_KINDS = ("strike", "touchdown", "knee_stop")


class StartGaitError(WalktuneError):
    """The start gait does not walk, or has no converged stride to read."""


@dataclass(frozen=True)
class Phase:
    """One phase of the stride.

    mode: its contact mode; t_start, duration: s; x_start (18,): the
    simulated state at its start (after the previous event's reset);
    end_kind, end_detail: the event that ends it (`walktune.sim.result.Event`);
    guard_candidates: guard indices (`walktune.plant.layout.GUARDS` order) that the
    ending event can be; impact_names, impact_locked: the constraints of the
    impact of eq. (5) at its end (empty without an impact); x_end (18,): the
    simulated state at its end, before the event's reset (None where the
    rollout has no sample at the event).
    """

    mode: Mode
    t_start: float
    duration: float
    x_start: np.ndarray
    end_kind: str
    end_detail: str
    guard_candidates: tuple
    impact_names: tuple
    impact_locked: tuple
    x_end: np.ndarray | None = None

    @property
    def impact(self) -> bool:
        return self.end_kind in IMPACT_KINDS


@dataclass(frozen=True)
class Stride:
    """phases; x0 (18,): the state just after the first right heel strike's
    impact; period (s); stride_length (m); speed (m/s) of the whole rollout's
    metrics; result: the rollout it was read from."""

    phases: tuple
    x0: np.ndarray
    period: float
    stride_length: float
    result: Any

    def signature(self) -> tuple:
        """The mode sequence as the dynamics see it (`signature_of`)."""
        return signature_of(self.phases)


def effective_fwd(mode) -> int:
    """The forward flags of `mode` (bit 0 right, bit 1 left) that change its
    flow and guards: those of legs with the foot free and the knee held at
    its stop (state 3 or 4); the other legs' bits are 0."""
    out = 0
    for leg in (0, 1):
        if leg_state(mode.act, leg) == 4:  # foot free, knee at its stop (4 if forward, else 3)
            out |= mode.fwd & 1 << leg
    return out


def signature_of(phases) -> tuple:
    """(act, slide, effective fwd, end kind) per phase, with 'forward'
    counted as 'mode' (both end without an impact or a lost constraint; the
    modes on either side tell a real forward switch)."""
    return tuple((p.mode.act, p.mode.slide, effective_fwd(p.mode), "mode" if p.end_kind == "forward" else p.end_kind)
                 for p in phases)


def _guards(name: str) -> tuple:
    """Indices of the guards of entry `name` (`walktune.plant.layout.GUARDS`)."""
    return tuple(range(GUARDS.slice(name).start, GUARDS.slice(name).stop))


def _guard_candidates(kind: str, detail: str, old: Mode, new_act: int) -> tuple:
    contact, lo, hi = _guards("contact"), _guards("slide_lo"), _guards("slide_hi")
    if kind in IMPACT_KINDS:
        return tuple(contact[CONSTRAINTS.index(n)] for n in detail.split(",") if n)
    if kind == "liftoff":
        lost = [CONSTRAINTS.index(n) for n in detail.split(",") if n]
        return tuple(k for i in lost for k in (contact[i], lo[i], hi[i]))
    # 'mode' or 'forward' (module docstring): a sliding constraint starts or
    # ends, a force guard fires, or a watched leg's forward guard does
    return contact + lo + hi + _guards("forward")


def _recorded_act(res, t: float) -> int | None:
    """The held set the rollout recorded just after its event at t: the last
    sample at t (the state before the reset is recorded at t too, in the old
    mode); None when no sample after the reset is at t."""
    i = int(np.searchsorted(res.t, t + 1e-12, side="right")) - 1
    if i < 0 or abs(res.t[i] - t) > 1e-12:
        return None
    return int(res.active[i])


def _state_before(res, t: float) -> np.ndarray | None:
    """The state (18,) the rollout recorded at its event at t before the
    reset (the first sample at t), or None."""
    i = np.flatnonzero(np.abs(res.t - t) <= 1e-12)
    return np.r_[res.q[i[0]], res.qdot[i[0]]] if i.size else None


def _reported_mode(event) -> tuple[int | None, int | None]:
    """(act, slide) bit masks that a 'mode' event's detail reports
    ('act=110011 slide=000010', `walktune.sim.reset.event_kind`), else (None, None)."""
    m = re.fullmatch(r"act=([01]{6}) slide=([01]{6})", event.detail) if event.kind == "mode" else None
    return (int(m.group(1), 2), int(m.group(2), 2)) if m else (None, None)


def _phases_between(biped, gains, actuation, res, t1, t2):
    evs = [e for e in res.events if t1 - 1e-12 <= e.t <= t2 + 1e-12]
    phases = []
    for a, b in pairwise(evs):
        x = np.r_[a.q, a.qdot]
        act, slide = _reported_mode(a)
        if act is not None and act != _recorded_act(res, a.t):
            raise StartGaitError(f"the event at t = {a.t:.6f} s reports act={act:06b}, the rollout recorded"
                                 f" {_recorded_act(res, a.t)}: cannot read its mode")
        mode = select_mode(biped, gains, actuation, x, act=_recorded_act(res, a.t), slide=slide)
        dur = b.t - a.t
        if dur <= 0:
            raise StartGaitError(f"two events at the same time t = {a.t:.6f} s: cannot read a phase between them")
        new_act = 0
        names, locked = (), ()
        if b.kind in IMPACT_KINDS:
            arrivals = [n for n in b.detail.split(",") if n]
            names = tuple(CONSTRAINTS[i] for i in range(6) if mode.act >> i & 1 or CONSTRAINTS[i] in arrivals)
            locked = tuple(CONSTRAINTS[4 + leg] for leg in (0, 1) if knee_locked(mode.act, leg, mode.fwd))
        phases.append(Phase(mode, a.t, dur, x, b.kind, b.detail,
                            _guard_candidates(b.kind, b.detail, mode, new_act), names, locked, _state_before(res, b.t)))
    return phases


def read_stride(*, biped, gains, actuation: str, q0, duration: float = 10.0) -> Stride:
    """Simulate the gains from q0 (9,) for `duration` s and read the last
    complete stride (right heel strike to right heel strike). The stride
    before it must have the same mode sequence (a converged gait), else
    StartGaitError; a rollout that does not walk raises StartGaitError."""

    res = simulate(biped, gains, q0, duration=duration, actuation=actuation)
    return stride_of(biped=biped, gains=gains, actuation=actuation, result=res)


def stride_of(*, biped, gains, actuation: str, result) -> Stride:
    """The last complete stride of a rollout `result` (`read_stride`)."""
    res = result
    duration = res.t_end
    if res.status != "walking":
        raise StartGaitError(f"the start gait does not walk: {res.status} ({res.reason or 'no reason given'})")
    strikes = [e.t for e in res.events if e.kind == "strike" and "heel_r" in e.detail]
    if len(strikes) < 3:
        raise StartGaitError(f"the start gait has only {len(strikes)} right heel strikes in {duration:g} s;"
                             " need 3 to read a converged stride")
    t0, t1, t2 = strikes[-3:]
    prev = _phases_between(biped, gains, actuation, res, t0, t1)
    last = _phases_between(biped, gains, actuation, res, t1, t2)
    if signature_of(prev) != signature_of(last):
        raise StartGaitError("the start gait has not converged: its last two strides have different mode sequences"
                             f" ({len(prev)} and {len(last)} phases)")
    e1 = next(e for e in res.events if math.isclose(e.t, t1) and e.kind == "strike")
    e2 = next(e for e in res.events if math.isclose(e.t, t2) and e.kind == "strike")
    return Stride(tuple(last), np.r_[e1.q, e1.qdot], t2 - t1, float(e2.q[0] - e1.q[0]), res)
