"""Benchmark: one `joints --space all` gradient refinement (issue 9).

Starts from configs/gains/tuned_efficient.yaml (the CMA-ES best) at fig4,
0.81 m/s, with every nonzero Table II entry free (`--space all`), runs IPOPT
for --max-iter iterations and prints the NLP's size, the iterations, the
wall time, the time per iteration (and the load average beside it: the
machine is shared), and IPOPT's wall time in each callback (nlp_f, nlp_g,
nlp_grad_f, nlp_jac_g; the rest is IPOPT's own linear algebra). Target:
at most 10 min on one core. The optimiser's compiled flows are built on
the first run (`walktune.optimize._compiled`) and cached; that time is
printed as part of the build.

    nice -n 15 python bench/optimize.py [--max-iter 200] [--gains FILE]
"""
from __future__ import annotations

import argparse
import math
import os
import time

import walktune as wt
from walktune.config.paths import repo_configs_dir


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-iter", type=int, default=200)
    ap.add_argument("--gains", default=str(repo_configs_dir() / "gains" / "tuned_efficient.yaml"))
    ap.add_argument("--speed-tol", type=float, default=0.02)
    args = ap.parse_args()
    from walktune.optimize.nlp import StrideNLP
    from walktune.optimize.selection import select_all
    from walktune.optimize.sequence import read_stride

    biped = wt.Biped.default()
    table2 = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")
    gains = wt.Gains.from_yaml(args.gains)
    t0 = time.perf_counter()
    stride = read_stride(biped=biped, gains=gains, actuation="joints", q0=wt.initial_state("fig4", biped))
    sel = select_all(start=gains, reference=table2)
    nlp = StrideNLP(biped=biped, gains=gains, selection=sel, stride=stride, actuation="joints", speed=0.81,
                    speed_tol=args.speed_tol)
    t_build = time.perf_counter() - t0
    print(f"NLP: {nlp.w.shape[0]} variables, {nlp.g.shape[0]} constraints, {len(nlp.phases)} phases,"
          f" {len(sel.names)} gains; built in {t_build:.1f} s")
    its = []
    t1 = time.perf_counter()
    sol = nlp.solve(max_iter=args.max_iter, callback=lambda i, f, v, w: its.append((time.perf_counter(), f, v)))
    total = time.perf_counter() - t1
    n = max(sol.iterations, 1)
    print(f"IPOPT: {sol.status}, {sol.iterations} iterations in {total:.0f} s (incl. setup),"
          f" {total / n:.1f} s per iteration; NLP cot {sol.objective:.4f}, violation {sol.max_violation:.2e}")
    for name, (wall, cpu, calls) in sorted(sol.timing.items()):
        print(f"  {name:12s} {wall:8.2f} s wall, {cpu:8.2f} s CPU in {calls} calls"
              f" ({1e3 * cpu / max(calls, 1):.1f} ms CPU each)")
    cpu = sol.timing.get("total", (math.nan, math.nan, 0))[1]
    print(f"IPOPT CPU time {cpu:.0f} s, {cpu / n:.1f} s per iteration")
    print(f"load average {os.getloadavg()[0]:.2f} (2 cores, shared)")


if __name__ == "__main__":
    main()
