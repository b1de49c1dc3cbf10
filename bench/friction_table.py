"""What our gains do with Coulomb friction on flat ground: the table of docs/ground.md.

For Table II (in `ideal`), tuned_efficient and the speed library
(configs/gains/speeds/, in `joints`), 10 s from fig4 on flat ground with the
feet's friction coefficient mu = inf (today's no-slip feet), 1.0, 0.8, 0.6
and 0.4 (`simulate(..., friction=mu)`), prints a Markdown table: the
rollout's status (and when it ended, if it did not walk), its speed over
the window (m/s), the distance the feet slid over the whole run and within
the window [5, 10] s (m, both feet), the work the slipping feet's friction
dissipated (J, whole run), the largest friction ratio |F_t| / F_n of a
loaded foot (`Metrics.max_friction_ratio`: at most mu with Coulomb
friction) and of the impacts' impulses (`max_impact_friction_ratio`: the
plastic impacts of eq. (5) keep no slip, so this may exceed mu) and the
number of events at which no contact mode was consistent (the rollout then
goes on in the least-violating one, whose forces may leave the cone).

    python bench/friction_table.py [--duration 10]
"""
from __future__ import annotations

import argparse
import math
import time

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.config.paths import repo_configs_dir

MUS = (math.inf, 1.0, 0.8, 0.6, 0.4)


def _f(v: float, fmt: str = "{:.2f}") -> str:
    return "-" if v is None or not math.isfinite(v) else fmt.format(v)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    args = ap.parse_args()
    biped = wt.Biped.default()
    q0 = wt.initial_state("fig4", biped)
    sets = [("table2", "ideal"), ("tuned_efficient", "joints")]
    sets += [(p.stem, "joints") for p in sorted((repo_configs_dir() / "gains" / "speeds").glob("v*.yaml"))]
    print("| gains (actuation) | mu | status | speed m/s | slip m: run | window | friction work J | "
          "max friction ratio | impacts | inconsistent modes |")
    print("|" + " --- |" * 10)
    t0 = time.perf_counter()
    for name, actuation in sets:
        gains = wt.Gains.from_yaml(resolve_gains_path(name))
        for mu in MUS:
            res = wt.simulate(biped, gains, q0, duration=args.duration, actuation=actuation, friction=mu)
            m = res.metrics
            status = str(res.status.value)
            if res.status != "walking":
                status += f" at {res.t_end:.2f} s"
            win = m.window_slip if math.isfinite(mu) else 0.0
            print(f"| {name} ({actuation}) | {mu:g} | {status} | {_f(m.speed)} | {_f(sum(m.slip_distance), '{:.3f}')} "
                  f"| {_f(win, '{:.3f}')} | {_f(m.friction_work, '{:.1f}')} | {_f(m.max_friction_ratio)} "
                  f"| {_f(m.max_impact_friction_ratio)} | {m.inconsistent_modes} |", flush=True)
    print(f"\n({args.duration:g} s from fig4, flat ground; {time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
