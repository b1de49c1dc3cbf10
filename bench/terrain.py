"""Benchmark: a 10 s rollout on rough ground against flat ground.

Prints the wall and CPU time (median of --repeat runs after a warm-up,
which also compiles and loads the kernels) of the 10 s rollout of
configs/gains/tuned_efficient.yaml in `joints` from fig4 on flat ground and
on `rough:sigma=S,corr=0.3,seed=1` (the "_ground" kernels: the profile's
16-term Fourier series at every contact point and every stage), and their
ratio (target: at most 1.5x). Both runs have infinite friction unless
--friction MU gives the rough run Coulomb friction with slip (the flat run
keeps infinite friction: the target "a 10 s rollout with mu 0.8 on rough
ground takes at most 1.5x a flat, infinite-friction one"); the rough run
must walk for the ratio to mean anything (its status is printed): at mu 0.8
tuned_efficient falls on corr=0.3,seed=1 and walks on corr=0.2,seed=2.

    python bench/terrain.py [--repeat 5] [--sigma 0.01] [--corr 0.3] [--seed 1] [--friction 0.8]

Timings on a shared machine are inflated by its load, printed beside them.
The specialized kernels of the modes a run visits compile in the background
on first use; run it twice for the steady state.
"""
from __future__ import annotations

import argparse
import math
import os
import statistics
import time

import walktune as wt
from walktune.ground import parse_terrain


def _load() -> str:
    try:
        return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:
        return "load average unknown"


def _time(fn, repeat: int):
    out = fn()  # warm-up (loads, or on a new machine compiles, the kernels)
    walls, cpus = [], []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--sigma", type=float, default=0.01, help="RMS height of the rough ground, m (default 0.01)")
    ap.add_argument("--corr", type=float, default=0.3, help="correlation length of the rough ground, m (default 0.3)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the rough ground (default 1)")
    ap.add_argument("--friction", type=float, default=math.inf, help="mu of the rough run (default inf: no slip)")
    args = ap.parse_args()
    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path("tuned_efficient"))
    q0 = wt.initial_state("fig4", biped)
    rows = []
    for spec, mu in (("flat", math.inf), (f"rough:sigma={args.sigma:g},corr={args.corr:g},seed={args.seed}",
                                           args.friction)):
        terrain = parse_terrain(spec)
        wall, cpu, res = _time(lambda t=terrain, mu=mu: wt.simulate(biped, gains, q0, duration=10.0,
                                                                    actuation="joints", terrain=t, friction=mu),
                               args.repeat)
        rows.append((spec, wall, cpu, res))
        if math.isfinite(mu):
            spec += f" mu {mu:g}"
        print(f"{spec:32s} wall {wall * 1e3:7.1f} ms  cpu {cpu * 1e3:7.1f} ms  {res.status}, "
              f"{res.metrics.events} events, mean step {res.metrics.dt * 1e3:.2f} ms, "
              f"max friction ratio {res.metrics.max_friction_ratio:.2f}")
    ratio = rows[1][2] / rows[0][2]
    print(f"rough / flat (cpu): {ratio:.2f}x (target: at most 1.5x; {_load()})")


if __name__ == "__main__":
    main()
