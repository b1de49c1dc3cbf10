"""The guards of the hybrid plant (`walktune.plant.layout.GUARDS` order).

An event fires where a guard crosses below zero (the simulator's sign
convention, `walktune.sim.guards`): a held, watched constraint whose force
of eq. (7) reaches zero (liftoff), a free one whose gap closes (impact,
eq. (5)), a sliding one whose blend leaves [0, 1] ('blend') or whose KKT
multiplier or release force of eq. (13)/(15) reaches zero ('qp'), the fall
heights, a free leg with the knee at its stop crossing the hip (Fig. 3:
state 3 <-> 4), and with Coulomb friction a sticking foot's force reaching
its cone (stick -> slip) or a slipping foot's velocity reaching zero
(slip -> stick).
"""
from __future__ import annotations

from typing import Any

import casadi as ca

from walktune.plant.variant import PlantVariant, Sliding

__all__ = ["BIG", "guards"]

#: the value of a guard that cannot fire in a mode
BIG = 1e6


def guards(variant: PlantVariant, *, force: Any, gaps: Any, fall: Any, act: Any, slide: Any, mon: Any, fwd: Any,
           alpha: Any, nu: Any, h_min: Any, stick: Any = None, slip: Any = None) -> Any:
    """The guard vector (GUARDS order) from the constraint forces (6,), the
    gaps (6,), the fall terms (5,) of the model, the mode's flags, the
    sliding outputs alpha and nu of `walktune.plant.torques.actuate`, and
    h_min (m); stick, slip (2,): the feet's friction guards of the friction
    variants (`walktune.plant.friction.friction_terms`; not given: BIG
    constants, so that the other variants compile to today's arithmetic)."""
    held = act * (1 - slide)
    cg = held * (mon * force + (1 - mon) * BIG) + slide * BIG + (1 - act) * gaps
    if variant.sliding in (Sliding.QP, Sliding.QP1):
        glo = slide * nu + (1 - slide) * BIG
        ghi = slide * alpha + (1 - slide) * BIG  # the release force
    else:
        glo = slide * alpha + (1 - slide) * BIG
        ghi = slide * (1 - alpha) + (1 - slide) * BIG
    gfall = ca.vertcat(fall[0] - h_min, fall[1], fall[2])
    gfwd = []
    for leg in (0, 1):  # only a free foot with the knee at its stop switches 3 <-> 4
        watch = (1 - act[2 * leg]) * (1 - act[2 * leg + 1]) * act[4 + leg]
        gfwd.append(watch * (2 * fwd[leg] - 1) * fall[3 + leg] + (1 - watch) * BIG)
    stick = ca.DM.ones(2) * BIG if stick is None else stick
    slip = ca.DM.ones(2) * BIG if slip is None else slip
    return ca.vertcat(cg, glo, ghi, gfall, *gfwd, stick, slip)  # GUARDS order
