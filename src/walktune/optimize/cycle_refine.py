"""`walktune optimize --form cycle` end to end: `refine_cycle`.

The start gait -> its exact fixed point (`walktune.stability.sensitivity.newton.find_fixed_point_exact`) ->
IPOPT on the limit-cycle node (`cycle`, `cycle_ipopt`; or a node per step, `cycle_steps`) -> the simulator's verification of the candidates
(`verify`, the same as the RK4 form's: 20 s simulated, metrics 5-10 s, the last stride compared with the
orbit, from every start state). Nothing here prints; the outcome is a `refine.Refinement`.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from walktune.optimize.budget import Deadline, ipopt_time
from walktune.optimize.cycle import FD_STEP, CycleProblem
from walktune.optimize.cycle_ipopt import CycleSolution, solve_cycle
from walktune.optimize.cycle_steps import cycle_problem
from walktune.optimize.refine import SPEED_SLACK, STRIDE_DURATION, VERIFY_MARGIN, Refinement
from walktune.optimize.selection import GainSelection
from walktune.optimize.sequence import StartGaitError, read_stride
from walktune.optimize.verify import Verification, stride_cot, verify
from walktune.sim.kernels import Kernels
from walktune.stability.analysis import prepare
from walktune.stability.sensitivity.newton import find_fixed_point_exact

log = logging.getLogger(__name__)

__all__ = ["CANDIDATE_VIOLATION", "DEFAULT_BOUND", "refine_cycle"]

#: the default bound on floquet_max (the spectral radius of the stride map's Jacobian at the fixed point)
DEFAULT_BOUND = 0.5
#: a round's iterate farther than this from the node's constraints (closure in z units, speed m/s, rho) is not
#: projected; a candidate whose closure is farther than this from its limit cycle is not simulated
CANDIDATE_VIOLATION = 1e-3
#: the trust region of the scaled gains (value / |start|; angles in rad): its first half width, the smallest
#: before the rounds stop, and IPOPT's iterations per round
DELTA0 = 0.1
DELTA_MIN = 0.005
ROUND_ITER = 8
#: the fractions of a round's step tried when its point is not accepted
BACKTRACK = (0.5, 0.25)
#: a round whose start's rho is at most this fraction of the floquet bound runs IPOPT without the constraint
#: rho <= bound (and without d rho's four stride Jacobians per Jacobian evaluation); when a stride it evaluates
#: comes above this fraction, the round runs again with it. The acceptance checks the bound either way
STABILITY_ACTIVE = 0.8


# the lane libraries of the stride's modes compile while this waits; the specialized simulator kernels its
# rollouts ask for (which this process would not switch to) are queued at the end, not compiled meanwhile
@Kernels.deferring_special()
def refine_cycle(*, biped, gains, selection: GainSelection, actuation: str, q0, touching, start_name: str,
                 speed: float, speed_tol: float = 0.0, bound: float = DEFAULT_BOUND, max_iter: int = 30,
                 tol: float = 1e-6, verify_initials: dict | None = None, progress=None,
                 deadline: Deadline | None = None, n_candidates: int = 3, fd_step: float = FD_STEP,
                 round_report=None, nodes: int = 1) -> Refinement:
    """Optimise `selection` of `gains` on the limit cycle of the gait from q0 (9,) (touching: its contact points;
    start state `start_name`): min cot_positive of the stride s.t. the closure, |v - speed| <= speed_tol and
    floquet_max <= bound; then verify by simulation from q0 and from `verify_initials` ({name: q0}).
    IPOPT runs in trust-region rounds (`_trust_rounds`; round_report(TrustRound) after each); candidates: the
    n_candidates accepted rounds' limit cycles of lowest cot; the verified one of lowest simulated stride cot
    is returned. nodes: shooting nodes per stride (`cycle_steps.cycle_problem`: 1, the stride's start; 2, each
    heel strike). Raises
    `sequence.StartGaitError` when the start gait does not walk or has no fixed point;
    `budget.TimeBudgetExceeded` when the deadline leaves no time for IPOPT."""
    deadline = deadline or Deadline.after(None)
    t_sim = time.perf_counter()
    stride = read_stride(biped=biped, gains=gains, actuation=actuation, q0=q0, duration=STRIDE_DURATION)
    t_sim = time.perf_counter() - t_sim
    start = {k: stride.result.metrics.get(k, math.nan) for k in ("speed", "cot_positive", "ground_pull")}
    start["period"] = stride.period
    t1 = stride.phases[0].t_start
    start["cot_stride"] = stride_cot(biped, stride.result, t1, t1 + stride.period)
    P, z0 = prepare(biped, gains, q0, actuation=actuation, touching=touching)
    if P is None:
        raise StartGaitError(f"the start gait has no stride map: {z0}")
    fp = find_fixed_point_exact(P, z0)
    if not fp.converged:
        raise StartGaitError(f"the start gait has no fixed point (exact Newton: {fp.reason})")
    prob = cycle_problem(nodes=nodes, P0=P, gains=gains, selection=selection, fd_step=fd_step)
    x0 = prob.x0(fp.z)
    first = prob.evaluate(x0)
    if not first.ok:
        raise StartGaitError(f"the start gait's stride cannot be traced: {first.reason}")
    n_starts = 1 + len(verify_initials or {})
    reserve = VERIFY_MARGIN * n_starts * t_sim
    ipopt_seconds = ipopt_time(deadline, reserve=reserve, after="start gait and its fixed point")
    t_end = None if ipopt_seconds is None else time.perf_counter() + ipopt_seconds
    initials = {start_name: q0, **(verify_initials or {})}
    half = max(speed_tol + SPEED_SLACK, 2 * SPEED_SLACK)
    band = (speed - half, speed + half)
    verified: dict[bytes, Verification] = {}  # verify's outcome per limit cycle x: a round's, reused by its candidate
    failed: list[str] = []  # the start states that failed a verification, the latest last

    def check(x, pt):
        """`verify` of the limit cycle x (its CyclePoint pt), once per x (the same call gives the same outcome),
        the start states that failed before first and stopped at the first that fails: a gait that falls from one
        is refused after that run alone (its reasons then name that start only); a verified one ran from every
        start, its runs in `initials`' order: the Verification of the plain call."""
        key = np.asarray(x, float).tobytes()
        if key not in verified:
            orbit = {"speed": pt.speed, "cot_positive": pt.cot, "period": pt.period, "x0": prob.full_state(x)}
            order = sorted(initials, key=lambda n: failed[::-1].index(n) if n in failed else len(failed))
            v = verify(biped=biped, gains=prob.gains_at(x), actuation=actuation,
                       initials={n: initials[n] for n in order}, start=start_name, nlp_orbit=orbit,
                       signature=stride.signature(), speed_band=band, duration=STRIDE_DURATION,
                       stop_at_failure=True)
            if v.ok:
                v = dataclasses.replace(v, runs={n: v.runs[n] for n in initials})
            else:
                name = list(v.runs)[-1]
                failed[:] = [n for n in failed if n != name] + [name]
            verified[key] = v
        return verified[key]

    sol, rounds = _trust_rounds(prob, x0, speed=speed, speed_tol=speed_tol, bound=bound, max_iter=max_iter,
                                tol=tol, progress=progress, t_end=t_end, round_report=round_report,
                                judge=lambda x, pt: _judged(check(x, pt)))
    # the accepted rounds' points (on the exact limit cycle of their gains), the lowest cot first
    cands = [(f"round {r.round}'s limit cycle", r.x) for r in sorted(rounds, key=lambda r: r.cot) if r.accepted]
    cands = cands[:n_candidates]
    ver, chosen, label, best, cut, seen = None, None, "", math.inf, [], set()
    for i, (name, x) in enumerate(cands):
        if x.tobytes() in seen:
            continue
        seen.add(x.tobytes())
        if deadline.expired:
            cut.append(f"{len(cands) - i} of {len(cands)} candidates not simulated")
            break
        pt = prob.evaluate(x)  # an accepted round's limit cycle: the speed band is the simulator's to judge
        if not pt.ok or np.abs(pt.closure).max() > CANDIDATE_VIOLATION:
            log.info("%s: not on a limit cycle (%s): not simulated", name, pt.reason or "closure")
            continue
        g = prob.gains_at(x)
        v = check(x, pt)  # its round's verification (the same call)
        log.info("%s: node cot %.4f, verified %s", name, pt.cot, v.ok)
        if ver is None:
            ver = v
        if v.ok and v.sim["cot_stride"] < best:
            chosen, label, ver, best = (g, x, pt), name, v, v.sim["cot_stride"]
    fq = math.nan
    if chosen is not None:
        # floquet_max of the verified gains: their exact fixed point (from the node's z) and its Jacobian
        g, x, pt = chosen
        fpc = find_fixed_point_exact(prob.map_at(x), prob.stride_start(x))
        if fpc.converged and fpc.linearization is not None:
            fq = float(np.abs(np.linalg.eigvals(fpc.linearization.A)).max())
    if ipopt_seconds is not None and sol.status == "Maximum_WallTime_Exceeded":
        cut.insert(0, f"IPOPT stopped after {sol.iterations} iterations")
    its = max(sol.iterations, 1)
    rej = len(sol.rejected)
    sizes = {"variables": prob.n + prob.nz, "constraints": prob.nz + 2, "events": len(first.events),
             "nodes": prob.nodes, "gains": prob.n, "traced strides": sol.evaluations, "Jacobians": sol.jacobians,
             "rejected strides": rej}
    notes = [f"{deadline.label} {deadline.max_time:g} s ran out: {', '.join(cut)}"] if cut else []
    return Refinement(
        status=sol.status, verified=chosen is not None, gains=chosen[0] if chosen else None,
        values=selection.from_z(prob.split(chosen[1])[0]) if chosen else None, verification=ver, start=start,
        nlp_start_cot=first.cot, nlp_cot=chosen[2].cot if chosen else prob.evaluate(sol.x).cot, floquet_max=fq,
        iterations=sol.iterations, seconds=sol.seconds, per_iteration=sol.seconds / its,
        history=[(it, f, v) for it, f, v, _ in sol.iterates], sizes=sizes, candidate=label,
        note="; ".join(notes), rejected=list(sol.rejected))


@dataclass(frozen=True)
class TrustRound:
    """One round of `_trust_rounds`: its box's half width delta (scaled gains), IPOPT's status and
    iterations, whether its point was accepted, the exact limit cycle's x there (or None), cot, speed, rho,
    and why not accepted."""

    round: int
    delta: float
    status: str
    iterations: int
    accepted: bool
    x: np.ndarray | None
    cot: float
    speed: float
    rho: float
    why: str = ""


def _excess(pt, *, speed, speed_tol, bound) -> float:
    """How far a limit cycle lies outside the speed band (+ SPEED_SLACK, m/s) and the floquet bound."""
    return max(abs(pt.speed - speed) - speed_tol - SPEED_SLACK, pt.rho - bound, 0.0)


def _worse(pt, cur, *, speed, speed_tol, bound) -> str:
    """Why the limit cycle pt is not better than cur ('' when it is): a cycle within the speed band and the
    floquet bound beats one outside; two outside: the nearer; two within: the lower cot."""
    e, ec = _excess(pt, speed=speed, speed_tol=speed_tol, bound=bound), _excess(cur, speed=speed,
                                                                                  speed_tol=speed_tol, bound=bound)
    if e > 0 and e >= ec:
        return (f"its limit cycle walks {pt.speed:.4f} m/s with floquet_max {pt.rho:.4f}, no nearer to the speed"
                f" band and the bound {bound:g}")
    if e == 0 and ec == 0 and pt.cot >= cur.cot - 1e-6:
        return f"its limit cycle's cot {pt.cot:.5f} is no lower than {cur.cot:.5f}"
    return ""


def _trust_rounds(prob: CycleProblem, x0, *, speed, speed_tol, bound, max_iter, tol, progress, t_end,
                  round_report=None, judge=None):
    """IPOPT in rounds, each in a box of half width delta around the last accepted gains (a trust region):
    its point is projected onto the exact limit cycle of its gains (the exact Newton from its z) and accepted
    when that cycle keeps the start's events, the speed band (+ SPEED_SLACK) and the floquet bound,
    lowers the cot, and judge(x, point) finds nothing against it (a reason, or '': `_judged`, the simulator's
    verification: a small basin or a marginal phase the simulator takes otherwise is not in the node); an
    accepted round doubles delta, a rejected one quarters it. A round from a limit cycle whose rho is at most
    STABILITY_ACTIVE x bound runs without the constraint rho <= bound, and again with it when a stride it
    evaluated came above that (the acceptance checks the bound either way). Stops after max_iter IPOPT
    iterations in all, at delta < DELTA_MIN, or at t_end (perf_counter s). Returns (the last IPOPT solution with
    every round's iterates, rejections and counts, [TrustRound])."""
    lo, hi = prob.sel.z_bounds()
    x, cur = np.asarray(x0, float), prob.evaluate(x0)
    delta, used, it0 = DELTA0, 0, 0
    rounds: list[TrustRound] = []
    iterates, jacs, seconds, status = [], 0, 0.0, "Solve_Succeeded"
    while used < max_iter and delta >= DELTA_MIN:
        left = None if t_end is None else t_end - time.perf_counter()
        if left is not None and left <= 0:
            status = "Maximum_WallTime_Exceeded"
            break
        u = prob.split(x)[0]
        box = (np.maximum(lo, u - delta), np.minimum(hi, u + delta))

        def report(it, f, viol, it0=it0):
            if progress is not None:
                progress(it0 + it, f, viol)

        active = cur.rho > STABILITY_ACTIVE * bound
        while True:
            sol = solve_cycle(prob, x, speed=speed, speed_tol=speed_tol, bound=bound,
                              max_iter=min(ROUND_ITER, max_iter - used), tol=tol, progress=report, max_time=left,
                              box=box, stability=active)
            used += max(sol.iterations, 1)
            it0 += max(sol.iterations, 1) + 1
            iterates += [(it0 + r[0], *r[1:]) for r in sol.iterates]
            jacs, seconds, status = jacs + sol.jacobians, seconds + sol.seconds, sol.status
            if active or sol.rho_max <= STABILITY_ACTIVE * bound or used >= max_iter:
                break
            log.info("round %d: a stride reached floquet_max %.4f (bound %g): again with the bound", len(rounds) + 1,
                     sol.rho_max, bound)
            active = True
            left = None if t_end is None else t_end - time.perf_counter()
            if left is not None and left <= 0:
                break
        # IPOPT's point, else its iterate of lowest cot near the constraints, projected onto their limit cycles
        near = [r for r in sol.iterates if r[2] < CANDIDATE_VIOLATION and r[0] > 0]
        tries = [sol.x] + ([min(near, key=lambda r: r[1])[3]] if near else [])
        # then part of the way towards IPOPT's point (a gait that falls from a start state lies beyond a basin's
        # edge that the node does not see): the step halved, twice
        tries += [x + t * (sol.x - x) for t in BACKTRACK]
        why = ""
        for xr in tries:
            res = _project(prob, xr)
            why = res if isinstance(res, str) else ""
            if not why:
                assert not isinstance(res, str)
                xp, pt = res
                why = _worse(pt, cur, speed=speed, speed_tol=speed_tol, bound=bound)
            if not why and judge is not None:
                why = judge(xp, pt)
            if not why:
                break
        if why:
            rounds.append(TrustRound(len(rounds) + 1, delta, sol.status, sol.iterations, False, None, math.nan,
                                     math.nan, math.nan, why))
            log.info("round %d (delta %.3g): not accepted: %s", len(rounds), delta, why)
            if round_report is not None:
                round_report(rounds[-1])
            delta /= 4
            continue
        x, cur = xp, pt
        rounds.append(TrustRound(len(rounds) + 1, delta, sol.status, sol.iterations, True, xp, pt.cot, pt.speed,
                                 pt.rho))
        if round_report is not None:
            round_report(rounds[-1])
        delta *= 2
    out = CycleSolution(status, status == "Solve_Succeeded", used, x, iterates, list(prob.rejected),
                        prob.evaluations, jacs, seconds)
    return out, rounds


def _judged(v: Verification) -> str:
    """'' when the simulator verified a limit cycle (`verify.verify`, as the final candidates are: its gains walk
    STRIDE_DURATION s from each start state, with the start's mode sequence and on the node's orbit), else why
    not."""
    return "" if v.ok else "the simulator does not verify it: " + "; ".join(v.reasons)


def _project(prob: CycleProblem, x):
    """(x on the exact limit cycle of x's gains, its CyclePoint), or why not (a string): the stride's exact fixed
    point from x's stride start (`CycleProblem.on_cycle`: with two nodes the second one that stride's left strike)."""
    fp = find_fixed_point_exact(prob.map_at(x), prob.stride_start(x))
    if not fp.converged:
        return f"no limit cycle at its gains ({fp.reason})"
    xp = prob.on_cycle(x, fp.z)
    pt = prob.evaluate(xp)
    if not pt.ok:
        return f"its limit cycle is rejected: {pt.reason}"
    return xp, pt
