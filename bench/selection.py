"""Benchmark: the mode selection's CPU time at a rollout's events, with and without its screen.

At every mode selection of one 10 s rollout (default: tuned_efficient in
`joints` from fig4 on rough:sigma=0.01,corr=0.2,seed=2 with mu 0.8, the
rough run of `bench/terrain.py --friction 0.8 --corr 0.2 --seed 2`) times
`walktune.sim.reset.select_mode` there (the rollout's own flow in its mode)
with the screen of `walktune.sim.screen` and without it, --repeat times
alternating, and prints per variant the sum over the events of the least
CPU time, the trial evaluations (split by how many constraints slide) and
their time, and whether both made the same selection everywhere.

    python bench/selection.py [--repeat 15] [--gains tuned_efficient] [--terrain SPEC] [--friction 0.8]

The least of many passes is what a loaded shared machine inflates least;
its load average is printed beside the figures.
"""
from __future__ import annotations

import argparse
import functools
import math
import time
from collections import Counter
from typing import Any

import numpy as np

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.ground import parse_terrain
from walktune.sim import reset
from _timing import load_average


def _timed(select: Any, evaluate: Any, args: tuple[Any, ...], kw: dict[str, Any], screen: bool) -> tuple[Any, float]:
    c0 = time.process_time()
    sel = select(evaluate, *args, **kw, screen=screen)
    return sel, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--gains", default="tuned_efficient")
    ap.add_argument("--terrain", default="rough:sigma=0.01,corr=0.2,seed=2")
    ap.add_argument("--friction", type=float, default=0.8)
    args = ap.parse_args()
    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(resolve_gains_path(args.gains))
    run = functools.partial(wt.simulate, biped, gains, wt.initial_state("fig4", biped), duration=10.0,
                            actuation="joints", terrain=parse_terrain(args.terrain), friction=args.friction)
    run()  # warm-up: loads the kernels
    plain = reset.select_mode
    least = {False: 0.0, True: 0.0}
    evals = {False: Counter(), True: Counter()}
    kernel = {False: 0.0, True: 0.0}
    same = []

    def timed(evaluate: Any, x: np.ndarray, cand: int, fwd: int, **kw: Any) -> Any:
        """At the rollout's own selection (its flow in its mode there): both variants, --repeat times
        alternating, the least CPU time of each; then one counted pass of each."""
        best = {False: math.inf, True: math.inf}
        got = {}
        for _ in range(args.repeat):
            for screen in (False, True):
                got[screen], dt = _timed(plain, evaluate, (x, cand, fwd), kw, screen)
                best[screen] = min(best[screen], dt)
        for screen in (False, True):
            least[screen] += best[screen]

            def counted(x: np.ndarray, mode: Any, screen: bool = screen) -> Any:
                evals[screen][("0", "1", "2+")[min(mode.slide.bit_count(), 2)]] += 1
                t0 = time.process_time()
                out = evaluate(x, mode)
                kernel[screen] += time.process_time() - t0
                return out
            plain(counted, x, cand, fwd, **kw, screen=screen)
        same.append((got[False].mode, got[False].consistent, got[False].violation)
                    == (got[True].mode, got[True].consistent, got[True].violation))
        return got[True]

    reset.select_mode = timed
    try:
        res = run()
    finally:
        reset.select_mode = plain
    print(f"{args.gains} on {args.terrain}, mu {args.friction:g}: {res.status}, {res.metrics.events} events, "
          f"{len(same)} mode selections")
    for screen in (False, True):
        n = evals[screen]
        print(f"{'screened' if screen else 'unscreened':10s}: {least[screen] * 1e3:6.1f} ms CPU (the least of "
              f"{args.repeat} per selection, summed), {sum(n.values())} trial evaluations (sliding 0: {n['0']}, "
              f"1: {n['1']}, 2+: {n['2+']}; {kernel[screen] * 1e3:.1f} ms in them, one pass)")
    print(f"the same selection at every event: {all(same)} ({load_average()})")


if __name__ == "__main__":
    main()
