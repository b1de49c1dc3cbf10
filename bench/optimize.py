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

    nice -n 19 python bench/optimize.py [--max-iter 12] [--rounds 6] [--gains FILE]
"""
from __future__ import annotations

import argparse
import os
import time

import walktune as wt
from walktune.config.paths import repo_configs_dir


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-iter", type=int, default=12, help="IPOPT iterations per round (default 12)")
    ap.add_argument("--rounds", type=int, default=6, help="at most this many rounds (default 6)")
    ap.add_argument("--gains", default=str(repo_configs_dir() / "gains" / "tuned_efficient.yaml"))
    ap.add_argument("--speed-tol", type=float, default=0.02)
    args = ap.parse_args()
    from walktune.optimize.refine import refine
    from walktune.optimize.selection import select_all

    biped = wt.Biped.default()
    table2 = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")
    gains = wt.Gains.from_yaml(args.gains)
    sel = select_all(start=gains, reference=table2)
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


if __name__ == "__main__":
    main()
