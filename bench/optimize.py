"""Benchmark: one `joints --space all` gradient refinement.

Starts from configs/gains/tuned_efficient.yaml (the CMA-ES best) at fig4,
0.81 m/s (band +-0.02), with every nonzero Table II entry free (`--space
all`), and runs what `walktune optimize --max-iter N --rounds R
--verify-initials fig5,fig6` runs: per round the stride read off the
simulated gait, the NLP, IPOPT for N iterations, and the simulation of its
candidates from fig4, fig5 and fig6. Prints the NLP's size, the IPOPT
iterations, this process's CPU time (one core; the target is <= 10 min)
and wall time, the CPU time per iteration, IPOPT's CPU time in each
callback (nlp_g, nlp_grad_f, nlp_jac_g, ...; the rest of IPOPT's time is its
own linear algebra), the verified result and the load average (the machine
is shared: wall times are inflated). The optimiser's compiled flows are
built on the first run (`walktune.optimize._compiled`) and cached.

    nice -n 19 python bench/optimize.py [--max-iter 12] [--rounds 6] [--gains FILE] [--forms rk4,cycle]
        [--nodes 1,2]

--forms picks the optimiser's forms, run one after the other in this process:
rk4 (the multiple-shooting NLP above, the "before") and cycle (`walktune
optimize --form cycle`: the limit cycle as one node with the exact stride
derivatives and the floquet_max bound, --cycle-iter IPOPT iterations in all), once per --nodes count
(1: one node per stride, the default; 2: a node at each heel strike, `walktune.optimize.cycle_steps`; the
summary's row cycle2), back to back.
Each prints its lines, then one summary row per form: wall and CPU time,
iterations, the verified stride cot, speed and floquet_max.
"""
from __future__ import annotations

import argparse
import os
import time

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.config.paths import repo_configs_dir


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-iter", type=int, default=12, help="IPOPT iterations per round (default 12)")
    ap.add_argument("--rounds", type=int, default=6, help="at most this many rounds (default 6)")
    ap.add_argument("--gains", default=str(repo_configs_dir() / "gains" / "tuned_efficient.yaml"),
                    help="a gain file or a packaged name (default: tuned_efficient)")
    ap.add_argument("--speed-tol", type=float, default=0.02)
    ap.add_argument("--forms", default="rk4,cycle", help="comma-separated: rk4, cycle (default both)")
    ap.add_argument("--cycle-iter", type=int, default=30, help="the cycle form's IPOPT iterations (default 30)")
    ap.add_argument("--floquet-bound", type=float, default=0.5, help="the cycle form's bound (default 0.5)")
    ap.add_argument("--nodes", default="1", help="the cycle form's nodes per stride, comma-separated: 1, 2 (default 1)")
    args = ap.parse_args()
    forms = [f for f in args.forms.split(",") if f]
    bad = [f for f in forms if f not in ("rk4", "cycle")]
    if bad:
        ap.error(f"--forms {args.forms}: unknown form {bad[0]} (rk4, cycle)")
    nodes = [int(n) for n in args.nodes.split(",") if n.strip().isdigit()]
    if not nodes or any(n not in (1, 2) for n in nodes):
        ap.error(f"--nodes {args.nodes}: node counts 1, 2")
    rows = []
    for form in forms:
        for k in nodes if form == "cycle" else [1]:
            label = form if k == 1 else f"{form}{k}"
            print(f"== form {label}", flush=True)
            rows.append((label, *(run_rk4(args) if form == "rk4" else run_cycle(args, nodes=k))))
    print(f"{'form':6s} {'wall s':>8s} {'CPU s':>8s} {'iter':>5s} {'cot (stride)':>13s} {'speed':>7s}"
          f" {'floquet_max':>11s}")
    for form, wall, cpu, its, res in rows:
        s = res.verification.sim if res.verified else {}
        print(f"{form:6s} {wall:8.0f} {cpu:8.0f} {its:5d} {s.get('cot_stride', float('nan')):13.4f}"
              f" {s.get('speed', float('nan')):7.4f} {res.floquet_max:11.3f}"
              f"   start cot {res.start['cot_stride']:.4f}")


def _setup(args):
    from walktune.optimize.selection import select_all

    biped = wt.Biped.default()
    table2 = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")
    gains = wt.Gains.from_yaml(resolve_gains_path(args.gains))  # a file, or a packaged name (v0.81, ...)
    return biped, gains, select_all(start=gains, reference=table2)


def run_cycle(args, *, nodes: int = 1):
    """The cycle form (`walktune.optimize.cycle_refine.refine_cycle`) with `nodes` nodes per stride: (wall s, CPU s,
    iterations, Refinement)."""
    from walktune.config import load_initial_states
    from walktune.optimize.cycle_refine import refine_cycle

    biped, gains, sel = _setup(args)
    load0 = os.getloadavg()[0]
    wall0, cpu0 = time.perf_counter(), time.process_time()

    accepted = []

    def report(r):
        accepted.append(r.accepted)
        what = (f"accepted, cot {r.cot:.5f} at {r.speed:.4f} m/s, floquet_max {r.rho:.4f}" if r.accepted
                else f"not accepted: {r.why}")
        print(f"round {r.round} (+-{r.delta:.3g}): {r.iterations} iterations; {what}"
              f" ({time.process_time() - cpu0:.0f} s CPU so far)", flush=True)

    res = refine_cycle(biped=biped, gains=gains, selection=sel, actuation="joints",
                       q0=wt.initial_state("fig4", biped), touching=load_initial_states()["fig4"].contact,
                       start_name="fig4", speed=0.81, speed_tol=args.speed_tol, bound=args.floquet_bound,
                       max_iter=args.cycle_iter, verify_initials={n: wt.initial_state(n, biped) for n in ("fig5", "fig6")},
                       round_report=report, nodes=nodes)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    print(f"node: {res.sizes}")
    print(f"rounds accepted: {sum(accepted)} of {len(accepted)}")
    print(f"{res.iterations} IPOPT iterations; whole optimisation {cpu:.0f} s CPU, {wall:.0f} s wall")
    if res.verified:
        s = res.verification.sim
        print(f"verified ({res.candidate}): cot_positive {s['cot_positive']:.4f} (5-10 s), {s['cot_stride']:.4f}"
              f" (last stride) at {s['speed']:.4f} m/s, floquet_max {res.floquet_max:.3f}; start"
              f" {res.start['cot_stride']:.4f}")
    else:
        print("nothing verified")
    print(f"load average {load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end (2 cores, shared)")
    return wall, cpu, res.iterations, res


def run_rk4(args):
    """The RK4 multiple-shooting form (`walktune.optimize.refine.refine`): (wall s, CPU s, iterations,
    Refinement)."""
    from walktune.optimize.refine import refine

    biped, gains, sel = _setup(args)
    load0 = os.getloadavg()[0]
    wall0, cpu0 = time.perf_counter(), time.process_time()

    def report(r, res):
        sim = res.verification.sim if res.verified else {}
        print(f"round {r}: {res.iterations} iterations, IPOPT CPU {res.timing['total'][1]:.0f} s;"
              f" {'verified ' + format(sim['cot_stride'], '.4f') if res.verified else 'nothing verified'}"
              f" ({time.process_time() - cpu0:.0f} s CPU so far)", flush=True)

    res = refine(biped=biped, gains=gains, selection=sel, actuation="joints", q0=wt.initial_state("fig4", biped),
                 start_name="fig4", speed=0.81, speed_tol=args.speed_tol, max_iter=args.max_iter, rounds=args.rounds,
                 verify_initials={n: wt.initial_state(n, biped) for n in ("fig5", "fig6")}, round_report=report)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    n = max(res.iterations, 1)
    print(f"NLP: {res.sizes}")
    print(f"{res.iterations} IPOPT iterations; whole optimisation {cpu:.0f} s CPU ({cpu / 60:.1f} min),"
          f" {wall:.0f} s wall; {cpu / n:.2f} s CPU per iteration (all included)")
    for name, (w, c, calls) in sorted(res.timing.items()):
        print(f"  {name:12s} {w:8.2f} s wall, {c:8.2f} s CPU in {calls} calls ({1e3 * c / max(calls, 1):.1f} ms CPU each)")
    ipopt_cpu = res.timing.get("total", (0.0, 0.0, 0))[1]
    print(f"IPOPT {ipopt_cpu:.0f} s CPU ({ipopt_cpu / n:.2f} s per iteration); outside IPOPT (strides, NLP builds,"
          f" verification) {cpu - ipopt_cpu:.0f} s CPU")
    if res.verified:
        s = res.verification.sim
        print(f"verified ({res.candidate}): cot_positive {s['cot_positive']:.4f} (5-10 s), {s['cot_stride']:.4f}"
              f" (last stride) at {s['speed']:.4f} m/s; start {res.start['cot_stride']:.4f}")
    else:
        print("nothing verified")
    print(f"load average {load0:.2f} at the start, {os.getloadavg()[0]:.2f} at the end (2 cores, shared)")
    return wall, cpu, res.iterations, res


if __name__ == "__main__":
    main()
