"""Gradient refinement of a gain set on its periodic gait, end to end.

read the start gait's stride (`sequence`) -> build the NLP (`nlp`) -> IPOPT
-> simulate the result (`verify`). Nothing here prints; progress goes to a
callback, the outcome is a `Refinement`.
"""
from __future__ import annotations

import dataclasses
import logging
import math
import time
from dataclasses import dataclass, field

from typing import Any

import numpy as np

from walktune.optimize.budget import Deadline, TimeBudgetExceeded, ipopt_time
from walktune.optimize.nlp import Objective, StrideNLP
from walktune.optimize.selection import GainSelection
from walktune.optimize.sequence import StartGaitError, read_stride
from walktune.optimize.verify import Verification, stride_cot, verify

log = logging.getLogger(__name__)

__all__ = ["CANDIDATE_VIOLATION", "NEAR_ORBIT_VIOLATION", "SPEED_SLACK", "STRIDE_DURATION", "Refinement",
           "candidate_iterates", "refine"]

#: NLP points whose constraint violation exceeds this are not simulated
CANDIDATE_VIOLATION = 0.05
#: the candidates also include the iterates of lowest objective among those
#: this near an orbit: a quasi-Newton run that lowers its objective while
#: leaving the orbit (violation 1e-2 and more) otherwise offers only points
#: whose simulated gait walks elsewhere, and the rounds stop
NEAR_ORBIT_VIOLATION = 1e-3
#: s: the start gait's stride and the verification's are read off runs this
#: long (the simulator's metrics keep their 5-10 s window). A joints gait
#: with a 2 s stride still changed by 0.058 (a joint rate) from its 4th to
#: its 5th stride: at 10 s the NLP's start was 0.058 off periodic, and the
#: rounds stopped there
STRIDE_DURATION = 20.0
#: the verification's time reserve against --max-time: this many times
#: the start gait's simulation per start state (the candidate's runs, its
#: stride, and the margin of a loaded machine)
VERIFY_MARGIN = 3.0
#: m/s: the simulated speed may leave the NLP's speed band by this much
#: (with --speed-tol 0: speed +- 2 SPEED_SLACK)
SPEED_SLACK = 0.005


@dataclass
class Refinement:
    """status: IPOPT's return status; verified: the exported candidate
    walks on the NLP's orbit; gains: that candidate (`Gains`) or None;
    values: its selected entries (flat units); verification: of the
    candidate (or of the last one tried); start: the start gait's simulated
    figures; nlp_start_cot, nlp_cot: the NLP's cot at the start and at the
    candidate; floquet_max: of the candidate's orbit (monodromy of the
    discretised stride); iterations; seconds (IPOPT wall time);
    per_iteration (s); history: (iteration, objective, violation) rows."""

    status: str
    verified: bool
    gains: Any
    values: np.ndarray | None
    verification: Verification | None
    start: dict
    nlp_start_cot: float
    nlp_cot: float
    floquet_max: float
    iterations: int
    seconds: float
    per_iteration: float
    history: list = field(default_factory=list)
    sizes: dict = field(default_factory=dict)
    candidate: str = ""
    #: IPOPT's time per callback: name -> (wall s, CPU s, evaluations) (`nlp.NLPSolution.timing`)
    timing: dict = field(default_factory=dict)
    #: what the time budget cut short ('' when nothing): IPOPT, candidates not simulated, the monodromy
    note: str = ""
    #: the cycle form's rejected strides (events changed, fell, missed the section): their reasons
    rejected: list = field(default_factory=list)

    def verified_candidate(self) -> tuple[Verification, np.ndarray]:
        """(verification, values) of the verified candidate; ValueError when none verified."""
        if not self.verified or self.verification is None or self.values is None:
            raise ValueError(f"refinement {self.status}: no verified candidate")
        return self.verification, self.values


def refine(*, biped, gains, selection: GainSelection, actuation: str, q0, start_name: str, speed: float | None,
           speed_tol: float = 0.0, objective: Objective | str = Objective.COT, max_iter: int = 30, tol: float = 1e-5, h: float = 0.0025,
           verify_initials: dict | None = None, progress=None, max_time: float | None = None,
           n_candidates: int = 4, rounds: int = 1, round_report=None, deadline: Deadline | None = None) -> Refinement:
    """Optimise `selection` of `gains` on the periodic gait from q0 (9,)
    (start state `start_name`), then verify by simulation from it and from
    `verify_initials` ({name: q0}). progress(iteration, objective,
    violation) is called per IPOPT iteration; max_time: the wall-time
    budget of the whole refinement, s (all rounds: start gait, compile,
    guess, IPOPT, verification; `budget`), or deadline: the caller's
    (`budget.Deadline`, e.g. one that started with the command). Candidates: IPOPT's last point, the
    n_candidates iterates of lowest NLP objective, and the n_candidates of
    lowest objective among those within NEAR_ORBIT_VIOLATION of an orbit;
    each is simulated, and the verified one with the lowest simulated cot
    over its last stride is returned.

    rounds > 1: each round after the first starts again from the previous
    round's verified gains, on their own simulated gait (a fresh NLP at an
    exact orbit, as a trust region would: the quasi-Newton IPOPT drifts off
    the orbit after some iterations); the rounds stop at the first that
    verifies nothing better. When the start gait's speed lies outside the
    target band, the first round only seeks an orbit within the band
    (objective 'feasibility'), and the next rounds lower the cot from it.
    round_report(round, Refinement) is called
    after each round. Raises `sequence.StartGaitError` when the start gait
    does not walk; `budget.TimeBudgetExceeded` when the budget ends before
    the first round has a result (a later round cut short keeps the
    earlier rounds' result)."""
    deadline = deadline or Deadline.after(max_time)
    best: Refinement | None = None
    history: list = []
    iters, seconds = 0, 0.0
    timing: dict[str, tuple[float, float, int]] = {}
    cur_gains, cur_sel = gains, selection
    for r in range(max(1, rounds)):
        if r > 0 and deadline.expired:
            break
        try:
            res = _one_round(biped=biped, gains=cur_gains, selection=cur_sel, actuation=actuation, q0=q0,
                             start_name=start_name, speed=speed, speed_tol=speed_tol, objective=objective,
                             max_iter=max_iter, tol=tol, h=h, verify_initials=verify_initials, progress=progress,
                             deadline=deadline, n_candidates=n_candidates, it0=iters, reach_speed=r == 0)
        except StartGaitError:
            if r == 0:
                raise
            log.warning("round %d: the previous round's gait did not give a stride; stopping", r + 1)
            break
        except TimeBudgetExceeded as exc:
            if r == 0:
                raise
            log.warning("round %d: %s; the earlier rounds' result stands", r + 1, exc)
            break
        history += res.history
        iters += res.iterations
        seconds += res.seconds
        for k, v in res.timing.items():
            a = timing.get(k, (0.0, 0.0, 0))
            timing[k] = (a[0] + v[0], a[1] + v[1], a[2] + v[2])
        if rounds > 1:
            res.candidate = f"round {r + 1}, {res.candidate}" if res.candidate else ""
        if round_report is not None:
            round_report(r + 1, res)
        improved = res.verified and (best is None or not best.verified
                                     or _stride_cot(res) < _stride_cot(best))
        if best is None:
            best = res
        elif improved:  # the figures of the whole refinement's start stay those of round 1
            best = dataclasses.replace(res, start=best.start, nlp_start_cot=best.nlp_start_cot)
        if not improved:
            break
        cur_gains = res.gains
        cur_sel = dataclasses.replace(cur_sel, start=np.clip(res.verified_candidate()[1], cur_sel.low, cur_sel.high))
    if best is None:  # round 1 raises rather than leave no result
        raise RuntimeError("refine: no round gave a result")
    return dataclasses.replace(best, history=history, iterations=iters, seconds=seconds, timing=timing,
                               per_iteration=seconds / max(iters, 1))


def _stride_cot(res: Refinement) -> float:
    """The simulated last-stride cot of a verified refinement's candidate."""
    return float(res.verified_candidate()[0].sim["cot_stride"])


def candidate_iterates(iterates, *, objective: Objective, n: int) -> list:
    """The IPOPT iterates to simulate, from (iteration, objective,
    violation, w) rows: the n of lowest objective (of lowest violation in a
    'feasibility' round) among those within CANDIDATE_VIOLATION, then the n
    of lowest objective among those within NEAR_ORBIT_VIOLATION, each once;
    iteration 0 (the start) is never one. Returns [(iteration, w)]."""
    rank = (lambda r: r[2]) if objective == Objective.FEASIBILITY else (lambda r: r[1])
    near = sorted((r for r in iterates if r[2] < CANDIDATE_VIOLATION and r[0] > 0), key=rank)[:n]
    tight = sorted((r for r in iterates if r[2] < NEAR_ORBIT_VIOLATION and r[0] > 0), key=rank)[:n]
    out, seen = [], set()
    for it, _, _, w in near + tight:
        if it not in seen:
            seen.add(it)
            out.append((it, w))
    return out


def _one_round(*, biped, gains, selection: GainSelection, actuation: str, q0, start_name: str, speed, speed_tol,
               objective, max_iter, tol, h, verify_initials, progress, deadline: Deadline, n_candidates, it0,
               reach_speed=False) -> Refinement:
    """One round of `refine`: stride, NLP, IPOPT, verification of the candidates.

    reach_speed: when the start gait's speed lies outside the target band,
    this round only seeks the nearest orbit in the band (objective
    'feasibility'; the quasi-Newton steps of a cot round, cut short by the
    power slacks' bounds, leave the speed constraint violated)."""
    deadline.check("the start gait was simulated")
    t_sim = time.perf_counter()
    stride = read_stride(biped=biped, gains=gains, actuation=actuation, q0=q0, duration=STRIDE_DURATION)
    t_sim = time.perf_counter() - t_sim  # one STRIDE_DURATION run: the unit of the verification's cost
    # (1e-3 m/s of slack: a start on the band's edge, as a previous result is, needs no such round)
    start_speed = stride.stride_length / stride.period
    if reach_speed and speed is not None and abs(start_speed - speed) > speed_tol + 1e-3:
        log.info("start speed %.4f m/s outside %.3f +- %.3f: this round reaches the band first",
                 start_speed, speed, speed_tol)
        objective = Objective.FEASIBILITY
    start = {k: stride.result.metrics.get(k, math.nan) for k in ("speed", "cot_positive", "ground_pull")}
    start["period"] = stride.period
    t1 = stride.phases[0].t_start
    start["cot_stride"] = stride_cot(biped, stride.result, t1, t1 + stride.period)
    nlp = StrideNLP(biped=biped, gains=gains, selection=selection, stride=stride, actuation=actuation,
                    speed=speed, speed_tol=speed_tol, h=h, objective=objective, deadline=deadline)
    sizes = {"variables": int(nlp.w.shape[0]), "constraints": int(nlp.g.shape[0]), "phases": len(nlp.phases),
             "nodes": int(sum(p.n + 1 for p in nlp.phases)), "gains": len(selection.names)}
    nlp_start = nlp.solution(nlp.w0)
    history, iterates = [], []

    def cb(it, f, viol, w):
        history.append((it0 + it, f, viol))
        iterates.append((it, f, viol, w))
        if progress is not None:
            progress(it0 + it, f, viol)

    # IPOPT gets what is left after the verification of one candidate from every start state
    n_starts = 1 + len(verify_initials or {})
    reserve = VERIFY_MARGIN * n_starts * t_sim
    ipopt_seconds = ipopt_time(deadline, reserve=reserve, after="start gait, the compile and the guess")
    t0 = time.perf_counter()
    sol = nlp.solve(max_iter=max_iter, tol=tol, callback=cb, max_time=ipopt_seconds)
    seconds = time.perf_counter() - t0
    its = max(sol.iterations, 1)
    initials = {start_name: q0, **(verify_initials or {})}
    # candidates: IPOPT's point and the iterates of lowest objective (any
    # whose violation is small enough to be near an orbit); the simulator
    # judges each; the verified one of lowest simulated stride cot wins
    cands = [("IPOPT's final point", sol)]
    # the simulated speed must lie in the target band (the NLP's band on its
    # discretised orbit, widened by SPEED_SLACK)
    band = None
    if speed is not None:
        half = max(speed_tol + SPEED_SLACK, 2 * SPEED_SLACK)
        band = (speed - half, speed + half)
    for it, w in candidate_iterates(iterates, objective=objective, n=n_candidates):
        cands.append((f"iterate {it}", nlp.solution(w, status=sol.status, iterations=it)))
    cut = []
    if deadline.max_time is not None and sol.status == "Maximum_WallTime_Exceeded":
        cut.append(f"IPOPT stopped after {sol.iterations} iterations")
    ver, chosen, label, best = None, None, "", math.inf
    for i, (name, cand) in enumerate(cands):
        if deadline.expired:
            cut.append(f"{len(cands) - i} of {len(cands)} candidates not simulated")
            break
        if cand.max_violation > CANDIDATE_VIOLATION:
            log.info("%s: constraint violation %.3g: not simulated", name, cand.max_violation)
            continue
        g = selection.gains(gains, cand.gains)
        orbit = {"speed": cand.stride_length / cand.period, "cot_positive": cand.objective, "period": cand.period,
                 "x0": cand.X[0][:, 0]}
        v = verify(biped=biped, gains=g, actuation=actuation, initials=initials, start=start_name,
                   nlp_orbit=orbit, signature=stride.signature(), speed_band=band, duration=STRIDE_DURATION)
        log.info("%s: NLP cot %.4f, verified %s", name, cand.objective, v.ok)
        if ver is None:
            ver = v
        if v.ok and v.sim["cot_stride"] < best:
            chosen, label, ver, best = (g, cand), name, v, v.sim["cot_stride"]
    fq = math.nan
    if chosen is not None and deadline.expired:
        cut.append("floquet_max not computed")
    elif chosen is not None:
        try:
            fq = nlp.floquet_max(chosen[1].w)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:  # a singular system: say so
            log.warning("monodromy failed: %s", exc)
    label = (label + (" of the speed-reaching round" if objective == "feasibility" else "")) if chosen else ""
    return Refinement(
        status=sol.status, verified=chosen is not None, gains=chosen[0] if chosen else None,
        values=chosen[1].gains if chosen else None, verification=ver, start=start,
        nlp_start_cot=nlp_start.objective, nlp_cot=chosen[1].objective if chosen else sol.objective,
        floquet_max=fq, iterations=sol.iterations, seconds=seconds, per_iteration=seconds / its,
        history=history, sizes=sizes, candidate=label, timing=sol.timing,
        note=f"{deadline.label} {deadline.max_time:g} s ran out: {', '.join(cut)}" if cut else "")
