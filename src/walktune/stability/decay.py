"""The decay of a perturbation measured in the simulator, stride by stride.

From the fixed point, a small push (`PUSH` N s over 0.05 s at mid-stance of
the first stride), then the reduced state at each following right heel
strike: d_k = |z_k - z*|. Asymptotically d_{k+1} / d_k tends to floquet_max
(the dominant multiplier; with a complex pair it oscillates around it), so
`measured_ratio` is exp(slope) of a least-squares line through log d_k from
stride 2 (the faster modes have died out) up to the last stride where d_k is
still 100 times above the noise floor (the largest distance of a drift run
from z* alone, about 1e-8: event location and integration); at least three
strides, else NaN. The drift run also shows that the fixed point holds.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from walktune.sim.result import Push
from walktune.stability.return_map import strikes_of

__all__ = ["Decay", "measure_decay", "PUSH"]

PUSH = 5.0  # N s


@dataclass(frozen=True)
class Decay:
    """distances (n,): |z_k - z*| at the right heel strikes after the push
    (k = 1..n); drift (n,): the same without a push; measured_ratio: see the
    module docstring (NaN if too few strikes)."""

    distances: np.ndarray
    drift: np.ndarray
    measured_ratio: float
    first: int = 2
    last: int = 0


def measure_decay(P, z_star, period: float, t_push: float, *, strides: int = 10, impulse: float = PUSH,
                  first: int = 2) -> Decay:
    def dists(pushes):
        res = P.rollout(z_star, strides * period + 0.3 * period, pushes)
        hits = strikes_of(res.events, "r", start="r")[:strides]
        return np.array([np.linalg.norm(P.coords.reduce(e.q, e.qdot) - z_star) for e in hits])

    d = dists((Push(t_push, 0.05, impulse / 0.05),))
    drift = dists(())
    floor = 100.0 * max(float(np.max(drift)) if len(drift) else 0.0, 1e-12)
    k = first
    while k < len(d) and d[k] > floor:   # d[k] is stride k + 1
        k += 1
    last = k                              # strides first..last (1-based)
    ratio = math.nan
    if last - first >= 2:
        ks = np.arange(first, last + 1)
        slope = np.polyfit(ks, np.log(d[first - 1:last]), 1)[0]
        ratio = float(math.exp(slope))
    return Decay(d, drift, ratio, first, last)
