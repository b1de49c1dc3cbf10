"""Benchmark: wall time of the 10 s Table II rollout from fig4, per actuation mode.

Prints the median of 5 runs after one warm-up (which also loads, or on a new
machine compiles, the kernels) and the real-time factor (simulated s per wall s).
Target (issue 2): at most 0.5 s per rollout in each mode.

    python bench/rollout.py [--repeat 5] [--duration 10]
"""
from __future__ import annotations

import argparse
import statistics
import time

import walktune as wt
from walktune.config.paths import repo_configs_dir


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")
    q0 = wt.initial_state("fig4", biped)
    t0 = time.perf_counter()
    wt.simulate(biped, gains, q0, duration=0.1)
    print(f"kernel load (compile on a new machine): {time.perf_counter() - t0:.2f} s")
    fast = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2_fast.yaml")
    # Table II in both modes (the issue's target), and Fig. 5's gains in
    # joints, which walk the whole 10 s there (Table II falls in joints)
    for label, g, actuation in (("table2", gains, "ideal"), ("table2", gains, "joints"),
                                ("table2_fast", fast, "joints")):
        wt.simulate(biped, g, q0, duration=args.duration, actuation=actuation)  # warm-up
        times = []
        for _ in range(args.repeat):
            t = time.perf_counter()
            r = wt.simulate(biped, g, q0, duration=args.duration, actuation=actuation)
            times.append(time.perf_counter() - t)
        med = statistics.median(times)
        print(f"{label:11s} {actuation:7s} median {med:.3f} s over {args.repeat} runs, "
              f"real-time factor {r.t_end / med:.1f}x, status {r.status} at t = {r.t_end:.2f} s, "
              f"{len(r.t)} steps, {r.metrics['impacts']} impacts")


if __name__ == "__main__":
    main()
