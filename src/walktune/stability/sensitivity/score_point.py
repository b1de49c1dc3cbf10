"""A study's exact floquet_max score from a kept Jacobian (`score_fixed_point`).

A study's floquet_max needs the stride map's DP near its fixed point z*,
not z* itself. Newton from the trial's last heel strike z0 (already within
about 1e-3 of z* on the benchmark's gaits) solves (DP(z0) - I) dz = -(P(z0) - z0)
with the exact DP of one traced rollout and its replay
(`walktune.stability.sensitivity.newton.exact_linearization`); one plain rollout
at z1 = z0 + dz confirms it. The rule (`SCORE_STEP`): DP(z0) is kept, and its
spectral radius is the score, when

- the confirming rollout crosses and its residual |P(z1) - z1| is at most a
  tenth of z0's (Newton converges: `CONTRACTION`; or below `RESIDUAL_FLOOR`), and
- the distance it bounds, |dz| + |dz1| (dz1: the next Newton step from z1,
  solved with the same DP(z0): no rollout), is below `SCORE_STEP`.

So floquet_max is evaluated at a point within SCORE_STEP of z* (to first
order in the residuals). Cost: one traced rollout (as long as the trial's
last stride time and a little more), its replay, one plain rollout. Otherwise (a longer step, a residual that does not fall) the score
is the one of `find_fixed_point_exact` with the study's former settings
(tol 1e-8, DP kept within 1e-4 of z*), from z0's DP already computed.
`walktune stability --method exact` does not use this (its own REUSE_STEP).
"""
from __future__ import annotations

import numpy as np

from walktune.stability.fixed_point import FixedPoint, newton_direction
from walktune.stability.sensitivity.newton import exact_linearization, find_fixed_point_exact
from walktune.stability.sensitivity.stride import crossing

__all__ = ["CONTRACTION", "RESIDUAL_FLOOR", "SCORE_BOUND", "SCORE_STEP", "score_fixed_point"]

#: reduced units: the largest distance from z* of the iterate whose exact DP a study's floquet_max keeps. On the
#: benchmark's gaits, perturbed gains and a study's trials (both actuations, docs/stability.md "The study
#: score's kept Jacobian") floquet_max there is within 3.8e-4 of the converged one (steps from the trial's
#: strike up to 6.2e-4; the largest error per unit step 0.74, so about 7.4e-4 at SCORE_STEP: within
#: `SCORE_BOUND`; measured, not a proven bound).
SCORE_STEP = 1e-3
#: the stated bound of |floquet_max(kept) - floquet_max(converged)| under SCORE_STEP (absolute; fd's own error
#: is about 1e-6, a study's trials differ by about 1e-2); the tests check it on real gaits.
SCORE_BOUND = 1e-3
#: the confirming rollout's residual over the first one's at most: Newton converges from z0.
CONTRACTION = 0.1
#: reduced units: a confirming residual below this passes whatever z0's (the map's own noise, event location, is
#: about 1e-11: a z0 already at z* cannot show a tenfold fall).
RESIDUAL_FLOOR = 1e-10


def score_fixed_point(P, z0, *, score_step: float = SCORE_STEP, kernels: str = "lanes") -> FixedPoint:
    """The fixed point of a study's exact floquet_max score from z0 (module docstring): a FixedPoint whose
    linearization is the exact DP at z0 when the rule holds (z: z0 + dz, residual: |P(z1) - z1|, history: both
    residuals, iterations 1, reason '' ), else `find_fixed_point_exact`'s with the former settings (tol 1e-8,
    max_iter 6, reuse_step 1e-4, no confirming rollout after a step below the tolerance)."""
    z = np.asarray(z0, float).copy()
    # the traced rollout lasts about the trial's own stride time (1.02 x + 0.02 s, not the map's 1.12 x + 0.05 s:
    # the same stride to the bit, `stride._durations`)
    first = exact_linearization(P, z, kernels=kernels, period=P.period_guess)
    c = first.center
    if first.ok and c.ok:
        r0 = float(np.linalg.norm(c.z - z))
        dz, _ = newton_direction(first.A, c.z - z)
        if dz is not None and float(np.linalg.norm(dz)) < score_step:
            z1 = z + dz
            c1 = crossing(P, z1, period=c.period)
            if c1.ok:
                r1 = float(np.linalg.norm(c1.z - z1))
                dz1, _ = newton_direction(first.A, c1.z - z1)
                if (dz1 is not None and r1 <= max(CONTRACTION * r0, RESIDUAL_FLOOR)
                        and float(np.linalg.norm(dz)) + float(np.linalg.norm(dz1)) < score_step):
                    return FixedPoint(True, z1, r1, 1, c1.period, dict(c1.indicators), first, (r0, r1), "", c1)
    return find_fixed_point_exact(P, z, tol=1e-8, max_iter=6, reuse_step=1e-4, kernels=kernels, confirm=False,
                                  first=first)
