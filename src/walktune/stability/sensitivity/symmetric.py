"""The stride's fixed point and exact DP of a left-right symmetric gait from its step map
(`find_fixed_point_symmetric`), and the exact method's choice of route (`exact_fixed_point`).

A symmetric gait's stride is two mirror-image steps: with G the step map
(right heel strike to the next left one, mirrored: the section 'step' of
`walktune.stability.return_map`), P = G o G, a fixed point of G is one of P,
and there DP(z*) = DG(z*)^2 (the chain rule at G(z*) = z*), so the stride's
multipliers are the squares of the step's. Newton on G with its exact
Jacobian (`newton.find_fixed_point_exact` on the step section) costs traced
half strides and their replays instead of whole ones: what `walktune
stability --method exact` runs for a gait whose warm-up looks symmetric
(`score_point.trial_is_symmetric`, the study score's gate), the stride's
Newton otherwise (a limp: G has no fixed point near z0).

P and G o G are two numerical maps of one gait, not one map: the stride's
rollout carries on from its left strike with the held foot's drift off the
contact set (gaps about 2e-9), which G's chart re-solves at its start. So
G's fixed point z_G is off the stride's by that much (its stride residual
|P(z_G) - z_G| 2e-9 to 4e-8 on the benchmark's gaits, against Newton's
tolerance 1e-10). So G's Newton stops at a residual of `STEP_TOL` (1e-8:
its DG is then that close to z*'s, with no confirming step rollout), and one
more Newton step on P, with DG^2 for DP, from one plain stride rollout at
z_G, moves it onto the stride's fixed point: z = z_G - (DG^2 - I)^-1
(P(z_G) - z_G), off by about |DG^2 - DP| |dz| (below 1e-12). Its residual
is then the linear model's bound (`MISMATCH`), or measured by a caller
that rolls the stride out from z anyway (`confirmed`:
`walktune.stability.analysis`'s coordinate scales). From the warm-up's
strike G usually needs one full step, whose stride is traced once
(`_one_step`): its first half is G's rollout from z1 (G(z1), and DG(z1)
from its replay), its whole P(z1).

What is reported is the stride's: DP = DG(z_G)^2, C = C_G DG (the second
step's indicators at G(z_G) = z_G), the period and indicators of P(z_G) (or
of the confirming rollout). DG^2 is the exact Jacobian of G o G, not of P:
measured at the fixed points (five symmetric gaits of `bench/stability.py`,
docs/exact-derivatives.md), the multipliers within 3.9e-7 of the stride's
exact ones (the finite-difference oracle's within 4.5e-6 of them),
floquet_max within 5.9e-8, DG^2 within 4.9e-6 of DP's largest entry (a
derivative of the drift that P keeps and G o G does not).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from walktune.errors import SimulationError
from walktune.stability.fixed_point import FixedPoint, Linearization, newton_direction
from walktune.stability.return_map import strikes_of
from walktune.stability.sensitivity.newton import REUSE_STEP, exact_linearization, find_fixed_point_exact
from walktune.stability.sensitivity.score_point import (CURVATURE_MAX, SYMMETRY_GATE, stride_of_step,
                                                       trial_is_symmetric)
from walktune.stability.sensitivity.stride import _crossing_at, _rollout, crossing

__all__ = ["DRIFT_BOUND", "MISMATCH", "ROUTES", "STEP_TOL", "confirmed", "exact_fixed_point",
           "find_fixed_point_symmetric", "stride_of_step"]

#: reduced units: the largest stride residual |P(z_G) - z_G| at the step map's fixed point that the route takes as
#: the held foot's drift (measured 2.2e-9 to 4.1e-8 on the benchmark's symmetric gaits; 25x the largest); above
#: it P is not G o G to that level and the stride's Newton decides
DRIFT_BOUND = 1e-6
#: reduced units: the step map's residual |G(z_G) - z_G| at which its Newton stops and keeps DG(z_G) (z_G within
#: about this over s_min(DG - I) of G's fixed point: below `newton.REUSE_STEP`, so DG^2 is within about 1e-7 max |A|
#: of DG(z*)^2); the stride's step after it takes the rest of the residual with the stride's own
STEP_TOL = 1e-8
#: the stated bound of max |DG^2 - DP| / max |DG^2| near the fixed point (measured 1.4e-7 to 4.9e-6 on the
#: benchmark's symmetric gaits; tests/test_step_route.py checks it on two): the polishing step's predicted residual
#: is n MISMATCH max |DG^2| |dz| (n: the dimension; the norm of a matrix at most n times its largest entry) plus the
#: curvature's CURVATURE_MAX |dz|^2 / 2 (`score_point.CURVATURE_MAX`)
MISMATCH = 1e-5

#: the routes of `exact_fixed_point`: Newton on the step map (a symmetric gait) or on the stride map
ROUTES = ("step map", "stride")


def find_fixed_point_symmetric(P, z0, *, tol: float = 1e-10, max_iter: int = 12, reuse_step: float = 0.0,
                               kernels: str = "lanes", gate: float = SYMMETRY_GATE, step_tol: float = STEP_TOL,
                               confirm: bool = True) -> FixedPoint | None:
    """The stride map P's fixed point from z0 by Newton on its step map G and one step on P (module docstring):
    G's first full step by `_one_step` (one traced stride from z1 gives G(z1), DG(z1) and P(z1)), else
    `find_fixed_point_exact(G, z0, ...)` with tol step_tol (`STEP_TOL`) and these max_iter, reuse_step and
    kernels and P(z_G) from one plain rollout; tol: the stride's residual at the end. A FixedPoint at
    z = z_G + dz with the stride's linearization (`stride_of_step`: DG at G's last iterate; its z and center
    the stride's), iterations G's + 1, history G's and then |P(z_G) - z_G| and z's residual; with confirm,
    z's residual, period, indicators and crossing from one more plain rollout (measured); without, the
    residual the linear model's bound (`MISMATCH`) and the rest P(z_G)'s (a caller measures them:
    `confirmed`).

    None (the stride's Newton decides) when G's Newton does not converge, its fixed point is `gate` or more
    from z0 (reduced units: not the orbit the warm-up walked), rho(DG) >= 1 (a symmetric orbit whose step
    multiplier passes -1 is the one a limp leaves), P(z_G) is not reached or more than `DRIFT_BOUND` from z_G,
    or the residual at z (measured or bounded) is above tol."""
    z0 = np.asarray(z0, float)
    G = P.with_section("step")
    first = exact_linearization(G, z0, kernels=kernels)
    got = _one_step(P, G, z0, first, step_tol, kernels)
    if got is not None:  # the usual case: one full step on G, its traced stride giving DG, G(z1) and P(z1)
        step, c = got
    else:
        step = find_fixed_point_exact(G, z0, tol=step_tol, max_iter=max_iter, reuse_step=reuse_step,
                                      kernels=kernels, first=first)
        c = None
    lin = step.linearization
    if not step.converged or lin is None or float(np.linalg.norm(step.z - z0)) >= gate:
        return None
    if float(np.max(np.abs(np.linalg.eigvals(lin.A)))) >= 1.0:
        return None
    stride = stride_of_step(lin)
    if c is None:
        c = crossing(P, step.z, period=2.0 * step.period)
    r = float(np.linalg.norm(c.z - step.z)) if c.ok else float("inf")
    if not r <= DRIFT_BOUND:
        return None
    dz, _ = newton_direction(stride.A, c.z - step.z)
    if dz is None:
        return None
    z = step.z + dz
    step_norm = float(np.linalg.norm(dz))
    bound = len(z) * MISMATCH * float(np.abs(stride.A).max()) * step_norm + 0.5 * CURVATURE_MAX * step_norm ** 2
    fp = FixedPoint(True, z, bound, step.iterations + 1, c.period, dict(c.indicators),
                    dataclasses.replace(stride, z=z, center=c), (*step.history, r, bound), "", c)
    if confirm:
        c = crossing(P, z, period=c.period)
        return _measured(fp, c, tol)
    return fp if fp.residual <= tol else None


def _one_step(P, G, z0, first: Linearization, step_tol: float, kernels: str):
    """Newton's first full step on G from z0 (`first`: G's exact linearization at z0) when it is all G needs: the
    stride traced from z1 = z0 + dz (`stride._rollout`: its first half is G's own rollout from z1, to the bit, the
    fixed RK4 steps not depending on the rollout's length) gives G(z1), and when |G(z1) - z1| <= step_tol and
    < |G(z0) - z0|, DG(z1) (its first half replayed) and P(z1) from the same rollout: (G's FixedPoint at z1, P(z1)),
    one half-stride rollout fewer than `find_fixed_point_exact` and a plain P(z1). None otherwise (z0 already
    within step_tol, no crossing, a residual that does not fall that far: the general search decides)."""
    c0 = first.center
    if not (first.ok and c0.ok):
        return None
    r0 = float(np.linalg.norm(c0.z - z0))
    dz, _ = newton_direction(first.A, c0.z - z0)
    if dz is None or r0 <= step_tol:
        return None
    z1 = z0 + dz
    try:
        res, trace, i_hit = _rollout(P, z1, 2.0 * c0.period)
    except SimulationError:
        return None
    left = strikes_of(res.events[:i_hit], "l", start="r")
    if not left:
        return None
    i_left = res.events.index(left[0])
    c1, cP = _crossing_at(G, res, i_left), _crossing_at(P, res, i_hit)
    if not (c1.ok and cP.ok):
        return None
    r1 = float(np.linalg.norm(c1.z - z1))
    if not (r1 <= step_tol and r1 < r0):
        return None
    lin = exact_linearization(G, z1, kernels=kernels, traced=(res, trace, i_left))
    if not lin.ok:
        return None
    return FixedPoint(True, z1, r1, 1, c1.period, dict(c1.indicators), lin, (r0, r1), "", c1), cP


def _measured(fp: FixedPoint, c, tol: float) -> FixedPoint | None:
    """fp with its residual, period, indicators, history's last entry, crossing and linearization's center from
    c = P(fp.z); None when c is not ok or the residual is above tol."""
    if not c.ok:
        return None
    r = float(np.linalg.norm(c.z - fp.z))
    if not r <= tol:
        return None
    assert fp.linearization is not None
    return dataclasses.replace(fp, residual=r, period=c.period, indicators=dict(c.indicators),
                               history=(*fp.history[:-1], r), crossing=c,
                               linearization=dataclasses.replace(fp.linearization, center=c))


def confirmed(P, fp: FixedPoint, res, *, tol: float = 1e-10) -> FixedPoint | None:
    """`find_fixed_point_symmetric(confirm=False)`'s fp with its residual, period, indicators and crossing
    measured on `res`, a plain stride rollout of P from fp.z that reaches its right heel strike (its crossing
    is P(fp.z) to the bit: the fixed RK4 steps up to the strike do not depend on the rollout's length); None
    when the strike is missing, off the section, or the residual is above tol."""
    hits = strikes_of(res.events, "r", start="r")
    if not hits:
        return None
    return _measured(fp, _crossing_at(P, res, res.events.index(hits[0])), tol)


def exact_fixed_point(P, z0, events, *, kernels: str = "lanes", confirm: bool = True) -> tuple[FixedPoint, str]:
    """(the fixed point, its route in `ROUTES`) of `walktune stability --method exact` from z0, the last right
    heel strike of a warm-up rollout whose `events` these are: Newton on the step map when the warm-up looks
    symmetric (`trial_is_symmetric`) and the route holds (`find_fixed_point_symmetric`, with `confirm`), else
    on the stride (`find_fixed_point_exact`); tol 1e-10 and reuse_step `REUSE_STEP` on either."""
    if P.section == "stride" and trial_is_symmetric(P, events, z0):
        fp = find_fixed_point_symmetric(P, z0, reuse_step=REUSE_STEP, kernels=kernels, confirm=confirm)
        if fp is not None:
            return fp, ROUTES[0]
    return find_fixed_point_exact(P, z0, reuse_step=REUSE_STEP, kernels=kernels), ROUTES[1]
