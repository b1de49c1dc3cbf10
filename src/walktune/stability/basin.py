"""Basin sample: the fraction of random perturbations of the fixed point
that the gait returns from.

N perturbations dz of 2-norm r (reduced units), directions uniform on the
sphere (seeded `numpy.random.default_rng`), each rebuilt on the section's
manifold (`ReducedCoordinates.full`) and simulated for `STRIDES` strides;
converged: still walking and |z_k - z*| < `SHRINK` r at the last right heel
strike (with floquet_max 0.8 a perturbation shrinks to 0.17 r in 8 strides).
A perturbation whose contacts cannot be closed, or that puts a free point
below the ground, counts as not converged.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walktune.errors import SimulationError
from walktune.stability.return_map import strikes_of

__all__ = ["Basin", "basin_sample", "STRIDES", "SHRINK"]

STRIDES = 8
SHRINK = 0.25


@dataclass(frozen=True)
class Basin:
    """fraction converged of n samples of norm r (reduced units), seed."""

    fraction: float
    n: int
    r: float
    seed: int


def basin_sample(P, z_star, period: float, *, n: int = 12, r: float = 0.05, seed: int = 0) -> Basin:
    """See the module docstring. P: a `BipedReturnMap`."""
    rng = np.random.default_rng(seed)
    good = 0
    for _ in range(n):
        d = rng.normal(size=len(z_star))
        z = np.asarray(z_star, float) + r * d / np.linalg.norm(d)
        try:
            q, _ = P.coords.full(z)
        except SimulationError:
            continue
        free = [i for i, c in enumerate(("toe_r", "heel_r", "toe_l", "heel_l")) if c not in P.coords.active]
        if min(P.biped.gaps(q, P.slope)[free], default=1.0) < 0:
            continue
        res = P.rollout(z, STRIDES * period + 0.3 * period)
        hits = strikes_of(res.events, "r", start="r")
        if res.status != "walking" or len(hits) < STRIDES - 1:
            continue
        last = P.coords.reduce(hits[-1].q, hits[-1].qdot)
        if np.linalg.norm(last - z_star) < SHRINK * r:
            good += 1
    return Basin(good / n, n, r, seed)
