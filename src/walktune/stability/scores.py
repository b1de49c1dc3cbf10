"""The stability scores of a study (`floquet_max`, `gsn`, `push_margin`,
`basin`), computed from one rollout that walked, only when asked for.

The rollout's last right heel strike seeds the fixed point (no extra
warm-up); its scenario's gains, actuation and slope define the gait. Every
score is a finite float: a gait without a fixed point (did not walk, Newton
failed, the section's contact set changes) gets the penalties below, and an
unstable one (floquet_max >= 1) has floquet_max capped at FLOQUET_PENALTY
and gsn at GSN_PENALTY.
"""
from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Collection, Iterator

import numpy as np

import walktune
from walktune.errors import SimulationError
from walktune.stability.basin import basin_sample
from walktune.stability.fixed_point import find_fixed_point
from walktune.stability.gsn import DISTURBANCES, gait_sensitivity
from walktune.stability.margins import mid_stance, push_margin
from walktune.stability.return_map import BipedReturnMap, strikes_of

__all__ = ["STABILITY_SCORES", "FLOQUET_PENALTY", "GSN_PENALTY", "METHODS", "penalties", "scored_with",
           "stability_scores"]

log = logging.getLogger(__name__)

STABILITY_SCORES = ("floquet_max", "gsn", "push_margin", "basin")
#: floquet_max of a gait without a fixed point (and the cap of an unstable one).
FLOQUET_PENALTY = 2.0
#: gsn (sum over the named disturbances) of a gait without a stable fixed point.
GSN_PENALTY = 1000.0


#: the fixed point's Jacobian: central differences (fd), the exact derivatives (exact), or the exact
#: derivatives with floquet_max alone taken from the exact DP of the trial's last strike when Newton bounds its
#: distance to z* below 1e-3 (exact_quick: floquet_max within 1e-3 of the converged one, measured;
#: `walktune.stability.sensitivity.score_point`); the other scores under exact_quick are exact's
METHODS = ("fd", "exact", "exact_quick")
#: the method of the scores computed while `scored_with` is active (None: the callers' own, default fd)
_method: list[str] = []


@contextlib.contextmanager
def scored_with(method: str) -> Iterator[None]:
    """Inside, `stability_scores` called without a method uses `method` ('fd' or 'exact'), in this
    process: the callers that name none (`walktune.tuning.compare`, the library's checks). A study
    names its own in its file (`stability_method:`, `walktune.tuning.spec`), which this does not change."""
    if method not in METHODS:
        raise ValueError(f"method = {method!r}: expected one of {', '.join(METHODS)}")
    _method.append(method)
    try:
        yield
    finally:
        _method.pop()


def penalties(names: Collection[str]) -> dict[str, float]:
    """The penalty value of each asked score: floquet_max 2, gsn 1000,
    push_margin 0 N, basin 0."""
    table = {"floquet_max": FLOQUET_PENALTY, "gsn": GSN_PENALTY, "push_margin": 0.0, "basin": 0.0}
    return {n: table[n] for n in names}


def stability_scores(biped, gains, result, *, actuation: str, slope: float, names: Collection[str],
                     method: str | None = None, kernels: str = "lanes_own", robot=None,
                     friction: float = math.inf) -> dict:
    """{name: finite float} for the asked names (STABILITY_SCORES), from a
    `RolloutResult` of the gait. gsn: the sum of the GSN of the floor step
    (per m) and of the push (per N s); push_margin: min(forward, backward), N;
    basin: fraction of 12 perturbations of norm 0.05 (seed 0). DP is
    reused from the last Newton iteration when it was taken within 1e-4 of
    z* (`find_fixed_point(reuse_step=...)`): floquet_max to about 1e-4.
    method (None: the one of an active `scored_with`, else 'fd'): 'exact': Newton with the exact
    Jacobian instead
    (`walktune.stability.sensitivity.newton`: one traced rollout and its replay per
    iterate, DP reused alike within 1e-4, and for floquet_max alone no confirming rollout after a
    Newton step below the tolerance, `find_fixed_point_exact(confirm=False)`); 'exact_quick': as exact, but
    floquet_max alone is the exact DP of the trial's last strike z0 when Newton's step from there and the next
    are below 1e-3 together, i.e. rho at a point within 1e-3 of z*, within 1e-3 of the converged floquet_max
    (measured; `walktune.stability.sensitivity.score_point`: one traced rollout and its replay under a stated
    curvature bound, one plain rollout more outside it; for a left-right symmetric trial first the step map's
    rule, DP = DG^2, half a stride's rollouts and replay),
    else exact's search; its tangent kernels compile once
    per machine and contact mode; kernels: which ones, `walktune.stability.sensitivity.plant.KERNELS`, or
    'lanes_own', the default (`walktune.stability.sensitivity.stride.OWN_LANES`, spelt out here: that module
    loads the sensitivity stack): each mode's own lane library, so a resumed study scores as before, to the bit).
    robot: the `walktune.robot.RobotProfile` the gait runs on (None: the paper's world): the return
    map's rollouts run on it (fd only: the exact tangents model the paper's actuators, a ValueError).
    friction: the feet's Coulomb coefficient mu the return map's rollouts run with (inf: none given, the
    robot's friction_mu, else no slip; fd only: the exact saltation matrices do not cover the stick/slip
    events, a ValueError)."""
    if method is None:
        method = _method[-1] if _method else "fd"
    if method not in METHODS:
        raise ValueError(f"method = {method!r}: expected one of {', '.join(METHODS)}")
    if method != "fd" and robot is not None and not robot.is_paper:
        raise ValueError(f"method {method!r}: the exact tangents model the paper's actuators only (method 'fd' with"
                         " a robot profile)")
    if method != "fd" and math.isfinite(friction):
        raise ValueError(f"method {method!r} with friction = {friction:g}: the saltation matrices do not cover the"
                         " stick/slip events (method 'fd')")
    names = [n for n in STABILITY_SCORES if n in names]
    out = penalties(names)
    if not names or result is None or result.status != "walking":
        return out
    hits = strikes_of(result.events, "r")
    if len(hits) < 3:
        return out
    if biped is None:
        biped = walktune.Biped.default()
    try:
        P = BipedReturnMap(biped=biped, gains=gains, actuation=actuation, q_ref=hits[-1].q, qdot_ref=hits[-1].qdot,
                           period_guess=hits[-1].t - hits[-2].t, slope=slope, robot=robot, friction=friction)
        z0 = P.coords.reduce(hits[-1].q, hits[-1].qdot)
        if method != "fd":
            # deferred: only the exact method needs this; it loads the sensitivity stack (~0.1 s)
            from walktune.stability.sensitivity.newton import find_fixed_point_exact

            if method == "exact_quick" and set(names) == {"floquet_max"}:  # DP kept within 1e-3 of z* (score_point)
                from walktune.stability.sensitivity.score_point import score_fixed_point, trial_is_symmetric

                # a symmetric gait's score takes the step map first (half a stride's rollouts and replay)
                fp = score_fixed_point(P, z0, kernels=kernels, symmetric=trial_is_symmetric(P, result.events, z0))
            else:  # floquet_max alone needs only DP: no confirming rollout after a step below the tolerance
                fp = find_fixed_point_exact(P, z0, tol=1e-8, max_iter=6, reuse_step=1e-4, kernels=kernels,
                                            confirm=set(names) != {"floquet_max"})
        else:
            fp = find_fixed_point(P, z0, tol=1e-8, max_iter=6, reuse_step=1e-4)
    except SimulationError as exc:  # physics: no fixed point is a penalty, never NaN; anything else is a bug
        log.info("stability scores: no fixed point (%s: %s)", type(exc).__name__, exc)
        return out
    if not fp.converged or fp.linearization is None or not fp.linearization.ok:
        return out

    rho = float(np.max(np.abs(np.linalg.eigvals(fp.linearization.A))))
    out["floquet_max"] = min(rho, FLOQUET_PENALTY) if "floquet_max" in out else None
    stable = rho < 1.0
    t_push = None
    if stable and ("gsn" in out or "push_margin" in out):
        t_push = mid_stance(P.rollout(fp.z, fp.period * 1.05).events, fp.period)
    if "gsn" in out and stable:
        total = sum(gait_sensitivity(P, fp.linearization, n, push_time=t_push).gsn for n in DISTURBANCES)
        out["gsn"] = min(total, GSN_PENALTY) if math.isfinite(total) else GSN_PENALTY
    if "push_margin" in out and stable:
        pm = push_margin(P, fp.z, fp.period)
        out["push_margin"] = float(min(pm.forward, pm.backward))
        out["push_forward"], out["push_backward"] = float(pm.forward), float(pm.backward)
    if "basin" in out and stable:
        out["basin"] = float(basin_sample(P, fp.z, fp.period).fraction)
    return {k: v for k, v in out.items() if v is not None}
