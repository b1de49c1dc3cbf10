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
order in the residuals).

**The step route, first** (a left-right symmetric gait: the trial's next left
strike, mirrored, within `SYMMETRY_GATE` of z0, `trial_is_symmetric`): the same rule
on the step map G (right heel strike to the next left one, mirrored:
`walktune.stability.return_map`, section 'step'), whose rollouts and replay
are half a stride's. A fixed point of G is one of P = G o G (the stride's
fixed point near z0, Newton's, is unique), and there DP(z*) = DG(z*)^2: the
stride's multipliers are the squares of the step's. So the kept Jacobian is
DG(z0)^2 (floquet_max rho(DG(z0))^2), at a point within SCORE_STEP of z*
as above; DG is z1's instead (the confirming step's traced rollout replayed)
when the confirming residual shows DG changing along the step by more than
`CURVATURE_BOUND`. Cost: a traced step, its replay, a traced confirming step:
1.96 stride rollouts instead of 3.48 for tuned_efficient in `joints`, 1.5-1.8
in `ideal` (least CPU, docs/stability.md). A gait that is not symmetric (G
has no fixed point near z0: a limp) fails the rule there and takes the
stride's (below).

**The stride's rule without its confirming rollout** (`bounded_score`, first on the stride): the same
rule with Newton's next residual bounded instead of measured, r1 = CURVATURE_MAX |dz|^2 / 2 (a stated
curvature bound of the stride map near z0, 15x the largest measured; plus the map's noise RESIDUAL_FLOOR)
and |dz1| <= r1 / s_min(DP(z0) - I),
when the traced stride's events keep their order over dz (`EVENT_MARGIN` times their first-order time shifts,
from the replay) and no impact is degenerate: DP(z0) is kept, the same matrix as the confirming rule's, so
floquet_max is the same to the bit. What it gives up: the check that the map near z0 bends no more than
stated (a contact the stride at z0 nearly makes is not seen). Cost: one traced rollout (as long as the
trial's last stride time and a little more) and its replay. When a bound does not hold, the rule with the
confirming rollout (one plain rollout more) decides. Otherwise (a longer step, a residual that does not
fall) the score is the one of `find_fixed_point_exact` with the study's former settings
(tol 1e-8, DP kept within 1e-4 of z*), from z0's DP already computed.
`walktune stability --method exact` does not use this (its own REUSE_STEP).
"""
from __future__ import annotations

import numpy as np

from walktune.stability.coordinates import mirror
from walktune.stability.fixed_point import FixedPoint, Linearization, newton_direction
from walktune.stability.return_map import strikes_of
from walktune.stability.sensitivity.newton import exact_jacobian, exact_linearization, find_fixed_point_exact
from walktune.stability.sensitivity.stride import OWN_LANES, crossing, traced_crossing

__all__ = ["CONTRACTION", "CURVATURE_BOUND", "CURVATURE_MAX", "EVENT_MARGIN", "RESIDUAL_FLOOR", "SCORE_BOUND",
           "SCORE_STEP", "SYMMETRY_GATE", "bounded_score", "score_fixed_point", "stride_of_step", "trial_is_symmetric"]

#: reduced units: the largest distance from z* of the iterate whose exact DP a study's floquet_max keeps. On the
#: benchmark's gaits, perturbed gains and a study's trials (both actuations, docs/stability.md "The study
#: score's kept Jacobian") floquet_max there is within 3.8e-4 of the converged one (steps from the trial's
#: strike up to 6.2e-4; the largest error per unit step 0.74, so about 7.4e-4 at SCORE_STEP: within
#: `SCORE_BOUND`; measured, not a proven bound).
SCORE_STEP = 1e-3
#: the stated bound of |floquet_max(kept) - floquet_max(converged)| under SCORE_STEP (absolute; fd's own error
#: is about 1e-6, a study's trials differ by about 1e-2); the tests check it on real gaits.
SCORE_BOUND = 1e-3
#: the step route keeps DG(z0) when 2 r1 / |dz| is at most this (r1 = |G(z1) - z1| ~ |D2G[dz, dz]| / 2 after
#: Newton's step dz: how much DG changes along the step), else DG(z1) from the confirming rollout's replay (z1
#: within |dz1| of z*). Measured, DG(z0)^2's floquet_max error over 2 r1 / |dz| was 0.16-1.7 (four trials,
#: docs/stability.md), so 2e-4 keeps DG(z0) within about 3.4e-4 of the converged floquet_max.
CURVATURE_BOUND = 2e-4
#: reduced units: `trial_is_symmetric`'s bound on the distance from z0 of the trial's next left strike, mirrored
#: (the trial's own step residual, about the step map's |G(z0) - z0|: 7.5e-4 for tuned_efficient in `joints`);
#: ten SCORE_STEPs, so that no symmetric gait the rule could accept is left out
SYMMETRY_GATE = 1e-2
#: reduced units: the stride's rule without its confirming rollout (`bounded_score`) takes the stride map's
#: curvature as at most this, |D2P(z)[u, u]| <= CURVATURE_MAX |u|^2 within SCORE_STEP of z0, and so Newton's next
#: residual after the step dz as at most CURVATURE_MAX |dz|^2 / 2. Measured (2 r1 / |dz|^2 from the confirming
#: residual r1, docs/stability.md "The stride's rule without its confirming rollout"): 0.011-0.50 on the
#: benchmark's gaits (but Table III's, whose r1 1.6e-11 is the map's noise, below RESIDUAL_FLOOR), 0.0013-3.2 on
#: the walking trials of `bench/study_stability.py --trials 12` (3.2 at a step of 2.6e-5); 50 is 15x the
#: largest. A stated bound, not a checked one: a map that bends more near z0 (a contact the stride at z0 nearly
#: makes) is not seen without the rollout.
CURVATURE_MAX = 50.0
#: `bounded_score`: every two consecutive events of z0's traced stride (and the first from the section's strike)
#: at least this many times their first-order time shifts over Newton's step apart (|dt/dz . dz| each, from the
#: replay), so that no two events change order within the step (an event sequence the replay did not
#: differentiate); measured margins 8.5e2-1.4e5 on the benchmark's gaits.
EVENT_MARGIN = 10.0
#: the confirming rollout's residual over the first one's at most: Newton converges from z0.
CONTRACTION = 0.1
#: reduced units: a confirming residual below this passes whatever z0's (the map's own noise, event location, is
#: about 1e-11: a z0 already at z* cannot show a tenfold fall).
RESIDUAL_FLOOR = 1e-10


def trial_is_symmetric(P, events, z0, *, gate: float = SYMMETRY_GATE) -> bool:
    """True when the trial's left heel strike right after its last right one z0 (`events`: the trial rollout's;
    z0: that right strike's reduced state on P's section; the left strike before it when none follows),
    mirrored, is on P's section within `gate` of z0 (`SYMMETRY_GATE`): the trial's own step map moves z0 by
    less than that, as a left-right symmetric gait's does near its fixed point, so its score tries the step
    route first (module docstring; a limp's steps differ by their asymmetry, and the rule decides in any case)."""
    right = strikes_of(events, "r")
    if len(right) < 2:
        return False
    t0 = right[-1].t
    left = strikes_of(events, "l")
    after = [e for e in left if e.t > t0]
    before = [e for e in left if right[-2].t < e.t < t0]
    pick = after[0] if after else before[-1] if before else None
    if pick is None:
        return False
    q, qd = mirror(pick.q, pick.qdot)
    if not P.coords.on_section(q, qd, tol=1e-6):
        return False
    return bool(np.linalg.norm(P.coords.reduce(q, qd) - np.asarray(z0, float)) < gate)


def _kept(M, z, first, score_step: float, confirm=crossing):
    """The rule (module docstring) on the map M (stride or step) from z with its exact linearization `first`
    at z: (z1, the confirming crossing, (r0, r1), what else `confirm` returned) when it holds, else None.
    confirm: the confirming crossing's function (`stride.crossing`, or `stride.traced_crossing`: with its
    traced rollout)."""
    c = first.center
    if not (first.ok and c.ok):
        return None
    r0 = float(np.linalg.norm(c.z - z))
    dz, _ = newton_direction(first.A, c.z - z)
    if dz is None or float(np.linalg.norm(dz)) >= score_step:
        return None
    z1 = z + dz
    got = confirm(M, z1, period=c.period)
    c1, more = got if isinstance(got, tuple) else (got, None)
    if not c1.ok:
        return None
    r1 = float(np.linalg.norm(c1.z - z1))
    dz1, _ = newton_direction(first.A, c1.z - z1)
    if (dz1 is not None and r1 <= max(CONTRACTION * r0, RESIDUAL_FLOOR)
            and float(np.linalg.norm(dz)) + float(np.linalg.norm(dz1)) < score_step):
        return z1, c1, (r0, r1), more
    return None


def bounded_score(z, first, J, *, score_step: float = SCORE_STEP) -> FixedPoint | None:
    """The stride's rule without its confirming rollout (module docstring), from z0 = z with z0's exact
    linearization `first` and the `StrideJacobian` J behind it: Newton's step dz = -(DP - I)^-1 (P(z0) - z0), the
    next residual bounded by r1 = CURVATURE_MAX |dz|^2 / 2 + RESIDUAL_FLOOR (the map's noise) and the next step by
    |dz1| <= r1 / s_min(DP - I); DP(z0) is kept when CURVATURE_MAX |dz|^2 / 2 <= max(CONTRACTION r0,
    RESIDUAL_FLOOR) (Newton converges), |dz| + |dz1| < score_step and the
    traced stride's events keep their order over dz (`EVENT_MARGIN`; no degenerate impact): a FixedPoint at
    z0 + dz with residual r1 (the bound, not a measured residual), history (r0, r1), z0's crossing, period and
    indicators; else None (the rule with the confirming rollout decides)."""
    c = first.center
    if J is None or not (first.ok and c.ok) or J.degenerate_impacts:
        return None
    r0 = float(np.linalg.norm(c.z - z))
    dz, _ = newton_direction(first.A, c.z - z)
    if dz is None:
        return None
    step = float(np.linalg.norm(dz))
    s_min = float(np.linalg.svd(first.A - np.eye(len(z)), compute_uv=False)[-1])
    bent = 0.5 * CURVATURE_MAX * step * step
    r1 = bent + RESIDUAL_FLOOR  # and the map's own noise (event location), which a measured r1 carries
    if not (s_min > 0.0 and bent <= max(CONTRACTION * r0, RESIDUAL_FLOOR) and step + r1 / s_min < score_step):
        return None
    shifts = [abs(float(dt @ dz)) for dt in J.per_event_time]
    times = (0.0, *J.times)
    for k in range(len(J.times)):  # event k (and the one before it, or the section's strike at t = 0)
        before = shifts[k - 1] if k else 0.0
        if times[k + 1] - times[k] <= EVENT_MARGIN * (shifts[k] + before):
            return None
    return FixedPoint(True, z + dz, r1, 1, c.period, dict(c.indicators), first, (r0, r1), "", c)


def stride_of_step(lin: Linearization) -> Linearization:
    """The stride's linearization at a symmetric fixed point from the step map's `lin` there (P = G o G, G(z*) =
    z*): A = DG^2, C = C_G DG; z and center (G(z)) the step's, h 0.0."""
    return Linearization(lin.z, lin.A @ lin.A, lin.C @ lin.A, 0.0, True, lin.center, "")


def _step_route(P, z, score_step: float, kernels: str) -> FixedPoint | None:
    """The step route (module docstring) from z: its FixedPoint when the rule holds on the step map, else None."""
    G = P.with_section("step")
    first = exact_linearization(G, z, kernels=kernels)
    kept = _kept(G, z, first, score_step, confirm=traced_crossing)
    if kept is None:
        return None
    z1, c1, history, traced = kept
    lin = first
    step = float(np.linalg.norm(z1 - z))
    if 2.0 * history[1] > CURVATURE_BOUND * step:  # 2 r1 / |dz| > CURVATURE_BOUND: DG at z1
        if traced is None:  # (z1's crossing came from the map itself: nothing to replay)
            return None
        lin = exact_linearization(G, z1, kernels=kernels, traced=traced)  # the confirming rollout's replay
        if not lin.ok:
            return None
    return FixedPoint(True, z1, history[1], 1, 2.0 * c1.period, dict(c1.indicators), stride_of_step(lin), history,
                      "", c1)


def score_fixed_point(P, z0, *, score_step: float = SCORE_STEP, kernels: str = OWN_LANES,
                      symmetric: bool = False) -> FixedPoint:
    """The fixed point of a study's exact floquet_max score from z0 (module docstring): a FixedPoint whose
    linearization is the exact DP at z0 when the rule holds (z: z0 + dz, iterations 1, reason ''; under the
    curvature bound, `bounded_score`: residual the bound r1, history (r0, r1), crossing and period z0's; else,
    with the confirming rollout: residual |P(z1) - z1|, history both residuals, its crossing), else
    `find_fixed_point_exact`'s with the former settings (tol 1e-8, max_iter 6, reuse_step 1e-4, no confirming
    rollout after a step below the tolerance). kernels: `OWN_LANES` by default (each mode's own lane library:
    the scores a resumed study's journal holds, to the bit).

    symmetric (`trial_is_symmetric`): the step route first; when its rule holds, the linearization's A is
    DG^2 and C the step's C times DG (the stride's at a symmetric fixed point), with DG the step map's exact
    Jacobian at z0, or at z1 when the confirming residual shows DG changing along the step by more than
    `CURVATURE_BOUND` (the confirming rollout's replay); its center G there; the FixedPoint's z, residual and
    history are the step map's (|G(z1) - z1|), its crossing G(z1), its period twice G(z1)'s (a symmetric
    stride's)."""
    z = np.asarray(z0, float).copy()
    if symmetric and P.section == "stride":
        fp = _step_route(P, z, score_step, kernels)
        if fp is not None:
            return fp
    # the traced rollout lasts about the trial's own stride time (1.02 x + 0.02 s, not the map's 1.12 x + 0.05 s:
    # the same stride to the bit, `stride._durations`)
    first, J = exact_jacobian(P, z, kernels=kernels, period=P.period_guess)
    bounded = bounded_score(z, first, J, score_step=score_step)
    if bounded is not None:
        return bounded
    kept = _kept(P, z, first, score_step)
    if kept is not None:
        z1, c1, history, _ = kept
        return FixedPoint(True, z1, history[1], 1, c1.period, dict(c1.indicators), first, history, "", c1)
    return find_fixed_point_exact(P, z, tol=1e-8, max_iter=6, reuse_step=1e-4, kernels=kernels, confirm=False,
                                  first=first)
