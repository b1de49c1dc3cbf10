"""Shared helper of the energy tests: a rollout's energy balance over a window of time."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EnergyBalance:
    """Over [t0, t1] s of a rollout, J: work, the actuators' net work of eq. (15) (from the integrated work
    integrals, cot_positive and cot_absolute); change, the change of mechanical energy; impact_loss, the kinetic
    energy lost in the impacts of eq. (5) (an impact is a repeated sample time: the state just before the
    reset, then just after)."""

    work: float
    change: float
    impact_loss: float


def energy_balance(biped, res, *, t0: float = 5.0, t1: float = 10.0) -> EnergyBalance:
    """The `EnergyBalance` of the rollout `res` (a `RolloutResult`) over its samples in [t0, t1] s."""
    t, q, qd, m = res.t, res.q, res.qdot, res.metrics
    i0, i1 = np.flatnonzero((t >= t0 - 1e-9) & (t <= t1 + 1e-9))[[0, -1]]
    distance = m.speed * (t[i1] - t[i0])
    # cot_positive - (cot_absolute - cot_positive): the positive work less the negative one, per M g distance
    work = (2 * m.cot_positive - m.cot_absolute) * biped.params.M * biped.params.g * distance
    energy = [biped.total_energy(q[i], qd[i]) for i in range(len(t))]
    lost = sum(energy[i] - energy[i + 1] for i in range(i0, i1) if t[i + 1] == t[i])
    return EnergyBalance(work=float(work), change=float(energy[i1] - energy[i0]), impact_loss=float(lost))
