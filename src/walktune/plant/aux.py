"""The aux outputs of the plant (`walktune.plant.layout.AUX` order) and the
work rates integrated beside the state.

aux: the joint torques of eq. (15) and rates, the elements' torques and
rates of eq. (16), the multipliers of eq. (7), the gap accelerations, the
least normal force under the eq. (15) torques, the sliding outputs, the
gaps, their rates, the contact points along the ground and the ankles ahead
of the hip. `work_rates`: d/dt of the work integrals (the costs of
transport, `walktune.sim.metrics`).
"""
from __future__ import annotations

from typing import Any

import casadi as ca

from walktune.plant.layout import AUX

__all__ = ["NQ", "aux", "work_rates"]

#: the work integrals integrated beside the state (J): positive and absolute
#: work of the six joint actuators of eq. (15), positive work of the seven
#: spring-damper elements of eq. (16)
NQ = 3


def aux(*, u: Any, omega: Any, tau_el: Any, om_el: Any, lam: Any, gdd: Any, pull: Any, alpha: Any, nu: Any,
        gaps: Any, gdot: Any, s: Any, ahead: Any, u_cut: Any = None, loss: Any = None,
        friction: Any = None) -> Any:
    """The aux vector (AUX order) of its entries (u_cut, loss: zeros when not given: no robot's actuators;
    friction: the entries slip, f_t, v_t, a_t (8,) of the friction variants, zeros when not given;
    constants, so that today's variants compile to today's arithmetic)."""
    u_cut = ca.DM.zeros(6) if u_cut is None else u_cut
    loss = ca.DM.zeros(2) if loss is None else loss
    friction = ca.DM.zeros(8) if friction is None else friction
    return ca.vertcat(u, omega, tau_el, om_el, lam, gdd, pull, alpha, nu, gaps, gdot, s, ahead, u_cut,
                      loss, friction)  # AUX order


def work_rates(aux: Any) -> Any:
    """d/dt of the work integrals (NQ,) from an aux vector (W): sum of
    max(u omega, 0), sum of |u omega| over the six joints, sum of max(tau_el
    omega_el, 0) over the seven elements."""
    pj = AUX.get(aux, "u") * AUX.get(aux, "omega")
    pe = AUX.get(aux, "tau_el") * AUX.get(aux, "omega_el")
    return ca.vertcat(ca.sum1(ca.fmax(pj, 0)), ca.sum1(ca.fabs(pj)), ca.sum1(ca.fmax(pe, 0)))
