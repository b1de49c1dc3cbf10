"""Benchmark: wall time of `walktune stability`'s full analysis and of
floquet_max alone, per gait; prints the numbers of the Stability table (docs/stability.md).

Gaits: the paper's four in `ideal` (Table II from fig4, fig5, fig6 with
k_d2 = 700, 800, 600; Table III from fig4: `walktune.experiments.gaits`)
and, in `joints`, configs/gains/tuned_efficient.yaml from fig4 and the Fig. 5
gait (Table II, k_d2 = 800, from fig5). Targets: full analysis
<= 60 s, floquet_max alone <= 10 s per gait.

A second table times floquet_max in the same run: prepare + Newton's fixed
point with the central-difference Jacobian (fd) and with the exact one
(`walktune.stability.sensitivity`), the exact one on the first CasADi chunk
kernels (before) and on the lane kernels (after); the exact Jacobian alone
on each, and the costs in rollouts of one stride (the same return map's
P(z*), timed here). Medians of 5 calls, after a warm-up call (the kernels
compile once per machine); the costs in rollouts also by this process's CPU
time (less moved by other processes on a shared machine), median and least.
Its last columns ("now"): the exact method as `walktune stability --method
exact` runs it now, a symmetric gait's fixed point from Newton on its step
map (`walktune.stability.sensitivity.symmetric`; route "step map"), the
columns before them the stride's Newton (route "stride"), the calls
interleaved in the same run. Target: exact floquet_max of a `joints` gait
<= 0.3 s and <= 8 rollouts.

A third table (--score) times a study's floquet_max score
(`walktune.stability.scores.stability_scores`, seeded by a trial's 10 s
rollout from fig4) with the central-difference and the exact Jacobian
(before: chunk kernels, after: lane kernels), beside the trial rollout
itself: the score off costs the rollout, on the rollout plus the score.
Target: the score <= 3 stride rollouts. Its last columns: exact_quick with the
stride's rule alone (before) and with a symmetric trial's step map first
(after), interleaved in the same run, by least CPU time of 7 calls over the
least of 7 plain rollouts P(z0).

A fourth (--rules): exact_quick's score by the stride's rule with its confirming rollout (before), the
stride's rule under its curvature bound (after) and today's (a symmetric trial's step map first),
interleaved with plain rollouts, least CPU time of 7 calls over the least plain rollout's, with the
return map's rollouts per call counted. Target: every rule <= 3 stride rollouts.

    python bench/stability.py [--only NAME] [--floquet] [--score] [--lanes] [--rules]   (--floquet, --score,
        --rules: that table only; --lanes: without the chunk kernels' "before" columns, printed "-": they
        compile for minutes when not cached)
"""
from __future__ import annotations

import argparse
import math
import time

import walktune as wt
from walktune.config import load_initial_states
from walktune.config.paths import repo_configs_dir
from walktune.stability import analyze, find_fixed_point, prepare

GAITS = (
    ("table2 fig4", "table2", "fig4", "ideal"),
    ("fig5 gait", "table2_fast", "fig5", "ideal"),
    ("fig6 gait", "table2_slow", "fig6", "ideal"),
    ("table3 fig4", "table3", "fig4", "ideal"),
    ("tuned_efficient", "tuned_efficient", "fig4", "joints"),
    ("fig5 gait", "table2_fast", "fig5", "joints"),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=None, help="run only gaits whose label contains this")
    ap.add_argument("--floquet", action="store_true", help="only the fd / exact floquet_max table")
    ap.add_argument("--score", action="store_true", help="only the study score's table")
    ap.add_argument("--lanes", action="store_true", help="skip the chunk kernels' 'before' columns")
    ap.add_argument("--rules", action="store_true", help="only the exact_quick score's rules, interleaved")
    args = ap.parse_args()
    biped = wt.Biped.default()
    states = load_initial_states()
    wt.simulate(biped, wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml"),
                wt.initial_state("fig4", biped), duration=0.1)  # load the kernels
    if args.rules:
        rules_table(biped, states, args.only)
        return
    if args.floquet or args.score:
        if args.floquet:
            floquet_table(biped, states, args.only, chunk=not args.lanes)
        if args.score:
            score_table(biped, states, args.only, chunk=not args.lanes)
        return
    print("| gait | mode | residual | floquet_max | measured decay | GSN floor (per m) | GSN push (per N s)"
          " | push fwd / bwd (N) | basin | t floquet_max (s) | t full (s) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for label, gfile, init, mode in GAITS:
        if args.only and args.only not in label:
            continue
        g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
        q0 = wt.initial_state(init, biped)
        contact = states[init].contact
        t0 = time.perf_counter()
        P, z0 = prepare(biped, g, q0, actuation=mode, touching=contact)
        fl_max = None
        if P is not None:
            fp = find_fixed_point(P, z0)
            if fp.converged:
                import numpy as np

                fl_max = float(np.max(np.abs(np.linalg.eigvals(fp.linearization.A))))
        t_fl = time.perf_counter() - t0
        t0 = time.perf_counter()
        rep = analyze(biped, g, q0, actuation=mode, touching=contact)
        t_full = time.perf_counter() - t0
        if rep.status != "ok":
            print(f"| {label} | {mode} | {rep.status}: {rep.reason} | | | | | | | {t_fl:.1f} | {t_full:.1f} |")
            continue
        pm, gs = rep.push_margin, rep.gsn
        print(f"| {label} | {mode} | {rep.fixed_point_residual:.1e} | {rep.floquet_max:.4f} |"
              f" {rep.decay.get('measured_ratio', float('nan')):.4f} | {gs['floor_step']:.3g} | {gs['push']:.3g} |"
              f" {pm['forward']:.0f} / {pm['backward']:.0f} | {rep.basin['fraction']:.2f} |"
              f" {t_fl:.1f} | {t_full:.1f} |", flush=True)
        assert fl_max is None or abs(fl_max - rep.floquet_max) < 1e-6
    print()
    floquet_table(biped, states, args.only, chunk=not args.lanes)


def score_table(biped, states, only, chunk: bool = True) -> None:
    """A study trial's floquet_max score, fd, exact (the first chunk kernels: before; the lane kernels:
    after) and exact_quick (the lane kernels, DP kept within 1e-3 of z*), beside the trial's own rollout;
    exact_quick also with the stride's rule alone (`score_point.trial_is_symmetric` forced False: the rule
    before a symmetric trial's score took the step map), the two interleaved, each by its least CPU time of
    `QUICK_CALLS` calls over the least of as many plain rollouts P(z0)."""
    from walktune.stability.return_map import BipedReturnMap, strikes_of
    from walktune.stability.scores import stability_scores
    from walktune.stability.sensitivity import score_point

    print("| gait | mode | trial rollout 10 s (s) | score fd (s) | score exact before (s) | score exact after (s)"
          " | floquet_max fd | floquet_max exact | exact after in stride rollouts | the same by CPU time"
          " | score exact_quick (s) | floquet_max exact_quick | exact_quick in stride rollouts (CPU)"
          " | exact_quick stride rule: floquet_max | stride rule: rollouts (least CPU) | step map first: rollouts"
          " (least CPU) | route |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    symmetric = score_point.trial_is_symmetric
    for label, gfile, init, mode in GAITS:
        if only and only not in label:
            continue
        g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
        t0 = time.perf_counter()
        res = wt.simulate(biped, g, wt.initial_state(init, biped), duration=10.0, actuation=mode,
                          touching=states[init].contact)
        t_roll = time.perf_counter() - t0
        out = {}
        for key, method, kernels in (("fd", "fd", "lanes"), ("before", "exact", "chunk"), ("after", "exact", "lanes"),
                                     ("quick", "exact_quick", "lanes")):
            if kernels == "chunk" and not chunk:
                out[key] = (math.nan, math.nan, math.nan)
                continue
            kw = dict(actuation=mode, slope=0.0, names=["floquet_max"], method=method, kernels=kernels)
            stability_scores(biped, g, res, **kw)  # warm: the kernels loaded (compiled once per machine)
            t0, c0 = time.perf_counter(), time.process_time()
            sc = stability_scores(biped, g, res, **kw)
            out[key] = (sc["floquet_max"], time.perf_counter() - t0, time.process_time() - c0)
        hits = strikes_of(res.events, "r")
        P = BipedReturnMap(biped=biped, gains=g, actuation=mode, q_ref=hits[-1].q, qdot_ref=hits[-1].qdot,
                           period_guess=hits[-1].t - hits[-2].t)
        z0 = P.coords.reduce(hits[-1].q, hits[-1].qdot)
        t_stride, cpu_stride = _rollout_times(P, z0)
        kw = dict(actuation=mode, slope=0.0, names=["floquet_max"], method="exact_quick")
        least = {"stride": math.inf, "step": math.inf}
        values = {}
        for _ in range(QUICK_CALLS):  # interleaved: the load moves both alike
            for rule in ("stride", "step"):
                score_point.trial_is_symmetric = symmetric if rule == "step" else (lambda *a, **k: False)
                try:
                    c0 = time.process_time()
                    values[rule] = stability_scores(biped, g, res, **kw)["floquet_max"]
                    least[rule] = min(least[rule], time.process_time() - c0)
                finally:
                    score_point.trial_is_symmetric = symmetric
        cpu_plain = min(_timed2(lambda: P(z0), 1)[2] for _ in range(QUICK_CALLS))
        route = "step map" if symmetric(P, res.events, z0) else "stride (not symmetric)"
        print(f"| {label} | {mode} | {t_roll:.2f} | {out['fd'][1]:.3f} | {out['before'][1]:.3f} | {out['after'][1]:.3f} |"
              f" {out['fd'][0]:.6f} | {out['after'][0]:.6f} | {out['after'][1] / t_stride:.1f} |"
              f" {out['after'][2] / cpu_stride:.1f} | {out['quick'][1]:.3f} | {out['quick'][0]:.6f} |"
              f" {out['quick'][2] / cpu_stride:.1f} | {values['stride']:.6f} | {least['stride'] / cpu_plain:.2f} |"
              f" {least['step'] / cpu_plain:.2f} | {route} |", flush=True)


#: calls of each exact_quick rule in `score_table` (their least CPU time)
QUICK_CALLS = 7


def rules_table(biped, states, only) -> None:
    """A study trial's exact_quick floquet_max score (`stability_scores`, 10 s trial rollouts as in `score_table`)
    by three rules, interleaved with plain rollouts P(z0) in one loop (the load moves them alike), each by its
    least CPU time of `QUICK_CALLS` calls over the least plain rollout's: the stride's rule with its confirming
    rollout (`score_point.bounded_score` off: the rule before it), the stride's rule under the curvature bound
    (`trial_is_symmetric` forced False), and today's (a symmetric trial's step map first); with each rule's
    floquet_max and its rollouts of the return map per call (counted)."""
    from walktune.stability.return_map import BipedReturnMap, strikes_of
    from walktune.stability.scores import stability_scores
    from walktune.stability.sensitivity import score_point

    print("| gait | mode | confirming stride rule: rollouts (least CPU) | map rollouts | stride rule: rollouts"
          " (least CPU) | map rollouts | step map first: rollouts (least CPU) | map rollouts | floquet_max confirming"
          " | floquet_max stride rule | floquet_max today | route |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    symmetric, bounded, plain_rollout = score_point.trial_is_symmetric, score_point.bounded_score, BipedReturnMap.rollout
    counted = [0]

    def rollout(self, *a, **k):
        counted[0] += 1
        return plain_rollout(self, *a, **k)

    rules = {"confirming": (lambda *a, **k: False, lambda *a, **k: None), "stride": (lambda *a, **k: False, bounded),
             "today": (symmetric, bounded)}
    for label, gfile, init, mode in GAITS:
        if only and only not in label:
            continue
        g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
        res = wt.simulate(biped, g, wt.initial_state(init, biped), duration=10.0, actuation=mode,
                          touching=states[init].contact)
        hits = strikes_of(res.events, "r")
        P = BipedReturnMap(biped=biped, gains=g, actuation=mode, q_ref=hits[-1].q, qdot_ref=hits[-1].qdot,
                           period_guess=hits[-1].t - hits[-2].t)
        z0 = P.coords.reduce(hits[-1].q, hits[-1].qdot)
        kw = dict(actuation=mode, slope=0.0, names=["floquet_max"], method="exact_quick")
        least = dict.fromkeys([*rules, "plain"], math.inf)
        values, calls = {}, {}
        BipedReturnMap.rollout = rollout
        try:
            for _ in range(QUICK_CALLS + 1):  # the first round warms the kernels, untimed
                for rule, (sym, bnd) in rules.items():
                    score_point.trial_is_symmetric, score_point.bounded_score = sym, bnd
                    counted[0] = 0
                    c0 = time.process_time()
                    values[rule] = stability_scores(biped, g, res, **kw)["floquet_max"]
                    spent = time.process_time() - c0
                    calls[rule] = counted[0]
                    least[rule] = min(least[rule], spent) if values.get("warm") else least[rule]
                c0 = time.process_time()
                P(z0)
                least["plain"] = min(least["plain"], time.process_time() - c0) if values.get("warm") else math.inf
                values["warm"] = 1.0
        finally:
            score_point.trial_is_symmetric, score_point.bounded_score = symmetric, bounded
            BipedReturnMap.rollout = plain_rollout
        route = "step map" if symmetric(P, res.events, z0) else "stride (not symmetric)"
        cells = " | ".join(f"{least[r] / least['plain']:.2f} | {calls[r]}" for r in rules)
        print(f"| {label} | {mode} | {cells} | {values['confirming']:.6f} | {values['stride']:.6f} |"
              f" {values['today']:.6f} | {route} |", flush=True)


def _rollout_time(P, z, n: int = 5) -> float:
    """s: the median of n plain stride rollouts P(z)."""
    return _rollout_times(P, z, n)[0]


def _rollout_times(P, z, n: int = 5) -> tuple[float, float]:
    """s: the medians of n plain stride rollouts P(z): wall time and this process's CPU time."""
    return _timed2(lambda: P(z), n)[1:]


def _timed2(fn, n: int = 3) -> tuple[object, float, float]:
    """(fn()'s last result, the median wall time of n calls, s, and their median CPU time of this process, s:
    on a shared machine the CPU time moves less with the others' load)."""
    ts, cs, out = [], [], None
    for _ in range(n):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    return out, sorted(ts)[n // 2], sorted(cs)[n // 2]


def _timed(fn, n: int = 3) -> tuple[object, float]:
    """(fn()'s last result, the median wall time of n calls, s)."""
    ts, out = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return out, sorted(ts)[n // 2]


def floquet_table(biped, states, only, chunk: bool = True) -> None:
    """floquet_max by central differences and exactly, on the first (chunk: before) and the lane (after)
    tangent kernels, on the stride's Newton (`find_fixed_point_exact`, as `walktune stability --method exact`
    ran it before the step route) and as `walktune stability --method exact` runs it now (`route`:
    `symmetric.exact_fixed_point`, a symmetric gait's step map first, without the confirming rollout, which the
    analysis's coordinate-scale rollout makes), timed in one run (medians of `FLOQUET_CALLS`, the calls
    interleaved; and the least CPU time of the calls over the least of 2 FLOQUET_CALLS plain rollouts')."""
    import numpy as np

    from walktune.stability.analysis import prepare_with_events
    from walktune.stability.sensitivity.newton import REUSE_STEP, exact_linearization, find_fixed_point_exact
    from walktune.stability.sensitivity.symmetric import exact_fixed_point

    print("| gait | mode | floquet_max fd | floquet_max exact | t fd (s) | t exact before (s) | t exact after (s)"
          " | Jacobian before (s) | Jacobian after (s) | one rollout (s) | after in rollouts | after in rollouts"
          " (CPU) | Jacobian after in rollouts | floquet_max now | t exact now (s) | now in rollouts"
          " | now in rollouts (CPU) | after in rollouts (least CPU) | now in rollouts (least CPU) | after least CPU (s)"
          " | now least CPU (s) | route |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
          " --- | --- | --- | --- |")
    for label, gfile, init, mode in GAITS:
        if only and only not in label:
            continue
        g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
        q0 = wt.initial_state(init, biped)

        def run(kernels):
            P, z0 = prepare(biped, g, q0, actuation=mode, touching=states[init].contact)
            fp = find_fixed_point(P, z0) if kernels is None else find_fixed_point_exact(
                P, z0, kernels=kernels, reuse_step=REUSE_STEP)  # the stride's Newton
            return P, fp, "stride"

        def now():
            P, z0, events = prepare_with_events(biped, g, q0, actuation=mode, touching=states[init].contact)
            fp, route = exact_fixed_point(P, z0, events, confirm=False)  # as `walktune stability --method exact`
            return P, fp, route

        calls = {"fd": lambda: run(None), "before": lambda: run("chunk"), "after": lambda: run("lanes"), "now": now}
        if not chunk:
            del calls["before"]
        for key in ("before", "after", "now"):
            if key in calls:
                calls[key]()  # warm: the kernels loaded (compiled once per machine)
        times: dict = {key: ([], []) for key in calls}
        got = {}
        for _ in range(FLOQUET_CALLS):  # interleaved: the load moves them alike
            for key, fn in calls.items():
                t0, c0 = time.perf_counter(), time.process_time()
                got[key] = fn()
                times[key][0].append(time.perf_counter() - t0)
                times[key][1].append(time.process_time() - c0)
        row = {key: (math.nan, math.nan, math.nan, math.nan) for key in ("fd", "before", "after", "now")}
        for key, (P, fp, route) in got.items():
            n = len(times[key][0]) // 2
            row[key] = (float(np.max(np.abs(np.linalg.eigvals(fp.linearization.A)))), sorted(times[key][0])[n],
                        sorted(times[key][1])[n], min(times[key][1]))
        P, fp, _ = got["after"]
        route = got["now"][2]
        t_before = _timed(lambda: exact_linearization(P, fp.z, kernels="chunk"))[1] if chunk else math.nan
        _, t_after = _timed(lambda: exact_linearization(P, fp.z, kernels="lanes"))
        t_roll, cpu_roll = _rollout_times(P, fp.z)
        cpu_least = min(_timed2(lambda: P(fp.z), 1)[2] for _ in range(2 * FLOQUET_CALLS))
        print(f"| {label} | {mode} | {row['fd'][0]:.7f} | {row['after'][0]:.7f} | {row['fd'][1]:.2f} |"
              f" {row['before'][1]:.2f} | {row['after'][1]:.3f} | {t_before:.3f} | {t_after:.3f} | {t_roll:.3f} |"
              f" {row['after'][1] / t_roll:.1f} | {row['after'][2] / cpu_roll:.1f} | {t_after / t_roll:.1f} |"
              f" {row['now'][0]:.7f} | {row['now'][1]:.3f} | {row['now'][1] / t_roll:.1f} |"
              f" {row['now'][2] / cpu_roll:.1f} | {row['after'][3] / cpu_least:.2f} | {row['now'][3] / cpu_least:.2f} |"
              f" {row['after'][3]:.3f} | {row['now'][3]:.3f} | {route} |", flush=True)


#: calls of each route in `floquet_table` (their median times, and their least CPU time over the least of twice as
#: many plain rollouts')
FLOQUET_CALLS = 5


if __name__ == "__main__":
    main()
