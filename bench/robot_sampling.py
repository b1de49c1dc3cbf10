"""The sampled controller against the continuous one: does the gait converge as the rate rises?

For tuned_efficient from fig4 and Table II from fig5 (both walk with the
continuous controller in `joints`), 10 s under the paper's actuators with the
controller sampled at 250 Hz, 1 kHz, 4 kHz and 16 kHz (zero-order hold, no
delay, exact sensors; the contact switches, the contact trigger and the
least force of walktune.robot's defaults), then the continuous controller:
status, time reached, speed, cost of transport, events, wall time. Prints a
Markdown table.

    python bench/robot_sampling.py
    python bench/robot_sampling.py --contact-trigger 0 --min-force-rate 1e4 --release-rate 0 --rates 250,1e3,4e3,16e3,64e3
    python bench/robot_sampling.py --contact-trigger 0 --min-force-rate 1e4 --release-accel 10 --rates 250,1e3,4e3,16e3,64e3

--contact-trigger S|none: a contact event triggers a controller sample S s
after it (`sampling.contact_trigger`, default none); --min-force-rate
N/s|none: the QP's least force is at most this over the rate
(`sampling.min_force_rate`, default none); --release-rate m/s and
--contact-gap m: the switches' (`sensors`, defaults 0.01 and 0.001);
--release-accel m/s^2|none: the release rate is at most this over the rate
(`sensors.release_accel`, default none); the second example is a converging
controller of docs/robot.md, the third the one the docs recommend;
--duration s.
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import time

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.robot import Sampling, Sensors, load_robot

RATES = (250.0, 1000.0, 4000.0, 16000.0)
CASES = (("tuned_efficient", "fig4"), ("table2", "fig5"))


def _f(x: float, fmt: str = ".3f") -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def _opt(text: str) -> float:
    """A number, or 'none' (math.inf: the option off)."""
    return math.inf if text.lower() in ("none", "null", "inf") else float(text)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rates", default=",".join(f"{r:g}" for r in RATES), help="Hz, comma-separated")
    ap.add_argument("--contact-trigger", type=_opt, default=Sampling().contact_trigger, help="s, or none")
    ap.add_argument("--min-force-rate", type=_opt, default=Sampling().min_force_rate, help="N/s, or none")
    ap.add_argument("--release-rate", type=float, default=Sensors().release_rate, help="m/s")
    ap.add_argument("--contact-gap", type=float, default=Sensors().contact_gap, help="m")
    ap.add_argument("--release-accel", type=_opt, default=Sensors().release_accel, help="m/s^2, or none")
    ap.add_argument("--duration", type=float, default=10.0, help="s")
    args = ap.parse_args(argv)
    rates = tuple(float(r) for r in args.rates.split(","))
    biped = wt.Biped.default()
    paper = load_robot("paper")
    sensors = dataclasses.replace(paper.sensors, contact_gap=args.contact_gap, release_rate=args.release_rate,
                                  release_accel=args.release_accel)
    print("| gains | start | controller | status (t) | speed m/s | cot_positive | events | wall s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for gains_name, start in CASES:
        gains = wt.Gains.from_yaml(resolve_gains_path(gains_name))
        for rate in (*rates, math.inf):
            sampling = Sampling(rate=rate, min_force_rate=args.min_force_rate, contact_trigger=args.contact_trigger)
            robot = None if math.isinf(rate) else dataclasses.replace(paper, name=f"{rate:g} Hz", sampling=sampling,
                                                                       sensors=sensors)
            t0 = time.perf_counter()
            r = wt.simulate(biped, gains, wt.initial_state(start), duration=args.duration, robot=robot)
            wall = time.perf_counter() - t0
            m = r.metrics
            status = m.status if m.status == "walking" else f"{m.status} ({m.t_end:.2f} s)"
            label = "continuous" if robot is None else f"{rate:g} Hz"
            print(f"| {gains_name} | {start} | {label} | {status} | {_f(m.speed, '.4f')} | {_f(m.cot_positive, '.4f')} |"
                  f" {m.events} | {wall:.2f} |", flush=True)


if __name__ == "__main__":
    main()
