"""The friction our gains need, on flat and rough ground: the table of docs/ground.md.

For Table II (in `ideal`), tuned_efficient and the speed library
(configs/gains/speeds/, in `joints`), 10 s from fig4, on flat ground and on
`rough:sigma=S,corr=0.3,seed=N` for S = 5, 10, 20 mm and seeds 1-5, prints
a Markdown table: how many runs walk (infinite friction: the feet never
slip), the largest per-foot friction ratio |F_t| / F_n the walking runs
needed over the whole run (`Metrics.max_friction_ratio`: feet carrying at
least 2 % of the weight; the start from the paper's rounded initial state
dominates it) and over the sustained gait (the window [5, 10] s), the largest ratio of the
impulses of its impacts of eq. (5) (`Metrics.max_impact_friction_ratio`),
and for
mu = 1.0, 0.8, 0.6, 0.4 how many walking runs never needed more than mu in
the window (their sustained gait would be the same with Coulomb friction mu;
the others would slip at some instant: what they then do with Coulomb
friction is bench/friction_table.py's table).

    python bench/ground_table.py [--seeds 5] [--duration 10]
"""
from __future__ import annotations

import argparse
import math

import numpy as np

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.config.paths import repo_configs_dir
from walktune.ground import parse_terrain

MUS = (1.0, 0.8, 0.6, 0.4)
SIGMAS = (0.005, 0.01, 0.02)


def _ratio(biped, res, load: float, t_from: float) -> float:
    best = math.nan
    for t, F, act in zip(res.t, res.forces, res.active):
        if t < t_from:
            continue
        for foot in (0, 1):
            pts = [2 * foot + k for k in (0, 1) if act >> (2 * foot + k) & 1]
            fn = sum(F[i] for i in pts)
            if pts and fn >= load * biped.params.M * biped.params.g:
                r = abs(sum(F[4 + i] for i in pts)) / fn
                best = r if math.isnan(best) or r > best else best
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    biped = wt.Biped.default()
    q0 = wt.initial_state("fig4", biped)
    sets = [("table2", "ideal"), ("tuned_efficient", "joints")]
    sets += [(p.stem, "joints") for p in sorted((repo_configs_dir() / "gains" / "speeds").glob("v*.yaml"))]
    grounds = [("flat", ["flat"])] + [(f"rough {s * 1e3:g} mm", [f"rough:sigma={s:g},corr=0.3,seed={k}"
                                                                  for k in range(1, args.seeds + 1)]) for s in SIGMAS]
    print("| gains (actuation) | ground | walks | max friction ratio: run | window | impacts | "
          + " | ".join(f"sticks at mu = {mu:g}" for mu in MUS) + " |")
    print("|" + " --- |" * (6 + len(MUS)))
    for name, actuation in sets:
        gains = wt.Gains.from_yaml(resolve_gains_path(name))
        for label, specs in grounds:
            walked, ratios, heavy, impacts = 0, [], [], []
            for spec in specs:
                res = wt.simulate(biped, gains, q0, duration=args.duration, actuation=actuation,
                                  terrain=parse_terrain(spec))
                if res.status == "walking":
                    walked += 1
                    ratios.append(res.metrics.max_friction_ratio)
                    heavy.append(_ratio(biped, res, 0.02, args.duration / 2))
                    impacts.append(res.metrics.max_impact_friction_ratio)
            worst = f"{max(ratios):.2f} | {max(heavy):.2f} | {max(impacts):.2f}" if ratios else "- | - | -"
            sticks = [f"{sum(r <= mu for r in heavy)}/{walked}" if walked else "-" for mu in MUS]
            print(f"| {name} ({actuation}) | {label} | {walked}/{len(specs)} | {worst} | " + " | ".join(sticks) + " |",
                  flush=True)
    print(f"\n(seeds 1-{args.seeds}, corr = 0.3 m, {args.duration:g} s from fig4; numpy {np.__version__})")


if __name__ == "__main__":
    main()
