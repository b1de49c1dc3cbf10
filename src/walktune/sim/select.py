"""The simulator's choice of a consistent contact mode at a state, for callers
outside a rollout (the optimiser's phase sequence: `walktune.optimize.sequence`).
"""
from __future__ import annotations

from typing import Any

import numpy as np

from walktune.plant.layout import AUX
from walktune.plant.mode import Mode
from walktune.plant.variant import Actuation
from walktune.sim import reset
from walktune.sim.modes import candidate_modes, violation
from walktune.sim.options import SimOptions
from walktune.sim.rollout import Rollout

__all__ = ["select_mode"]


def select_mode(biped: Any, gains: Any, actuation: str, x: Any, *, act: int | None = None, slide: int | None = None,
                options: SimOptions | None = None) -> Mode:
    """The consistent mode the simulator selects at state x (18,) after an
    event (the rollout's own `select`; no-slip anchors taken at x).

    act: the held set (bit mask) the rollout recorded after the event, or
    None. Events are located in time, so at a liftoff the leaving
    constraint's force is within the guard's threshold of 0, and a fresh
    selection (anchors at x, not the rollout's own) can keep it held. With
    act given, the mode is the first of the simulator's candidate modes
    (`walktune.sim.modes.candidate_modes`, its order of preference) that has
    this held set and is consistent, else the least violating one with it.

    slide: the sliding set (bit mask) the rollout reported for the event
    (a 'mode' event's detail), or None. At a force guard's zero the fresh
    selection can keep the force held (its no-slip anchors are x's, not the
    rollout's), so a reported set wins: the mode is (act, slide) with the
    freshly selected forward flags.
    """
    opt = options or SimOptions()
    x = np.asarray(x, float)
    ro = Rollout(biped, gains, actuation=Actuation(actuation), slope=0.0, pushes=(), controller_model=None, options=opt,
                 duration=1.0, x0=x)
    m = ro.switching.select(x, 0.0)
    if act is not None and slide is not None:
        m = Mode(int(act), int(slide), int(m.fwd))
    elif act is not None and int(m.act) != int(act):
        geo = ro.flow.geometry(x)
        cand = reset.candidates(AUX.get(geo, "gap"), AUX.get(geo, "gap_rate"), touch_gap=opt.touch_gap,
                                touch_vel=opt.touch_vel) | int(act)
        best, best_v = None, np.inf
        for mode in candidate_modes(cand, sliding=Actuation(actuation) is Actuation.JOINTS, max_sliding=opt.max_sliding + 1,
                                    prefer=opt.prefer, fwd=m.fwd):
            if mode.act != int(act):
                continue
            _, aux = ro.flow.evaluate(x, mode)
            if not np.isfinite(aux).all():
                continue
            v = violation(mode, cand, aux, opt.sliding)
            if v < best_v:
                best, best_v = mode, v
            if v == 0.0:
                break
        if best is None:
            raise RuntimeError(f"optimize: no mode with the recorded held set {act} can be evaluated at x")
        m = best
    return Mode(int(m.act), int(m.slide), int(m.fwd))
