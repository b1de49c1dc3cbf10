"""Where a robot profile's actuator limits stop a gait: fig6's start and the paper's pushes.

    python bench/robot_limits.py demand --gains v0.81 [--initial fig6] [--duration 2] [--robot human_scale]
    python bench/robot_limits.py start --gains v0.81 [--initial fig6] [--robot human_scale]
    python bench/robot_limits.py push --gains robot_v0.81 --initial fig4 --at 4 --force 200 [--robot human_scale]

demand: the gait in the paper's world (no limits) for --duration s, read against the
profile's limits (`walktune.robot.headroom`): per joint the peak |u|, the joint rate there,
the profile's limit at that rate, the time beyond it, and the least factors on the peak
torques and on the no-load speeds under which that trajectory's torques fit.

start: does the gait walk 10 s from --initial under the profile, and, by bisection, the
least factor on the peak torques (every joint alike, and each joint alone, the others as
shipped) and on the no-load speeds at which it does; the profiles are written under
results/robot_limits/ (`walktune simulate --robot FILE` runs them). Also: the profile with
both limits removed (rotor inertia, joint friction and motors kept), the paper's world, and
the paper's world in `ideal` (where the ground may pull on the foot). The time each joint
spends at its limit in the run as shipped, to the fall.

push: the same for one push (+-FORCE N for 0.2 s at --at s, 25 s runs, recovered as
`walktune push` judges it: no fall, periodic over the last 10 s), with the time each joint
is at its limit from the push to 2 s after it (or the fall).

The bisection assumes that walking is monotone in the factor; it checks a grid first
(1, 1.25, 1.5, 2, 3, 5) and says when the grid is not monotone.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import yaml

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.config import load_initial_states
from walktune.experiments.gaits import GaitSpec
from walktune.experiments.pushes import PushCase, push_case_runs
from walktune.robot import load_robot
from walktune.robot.headroom import headroom

OUT = Path("results") / "robot_limits"
GRID = (1.0, 1.25, 1.5, 2.0, 3.0, 5.0)
JOINTS = ("hip", "knee", "ankle")
NAMES = ("hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")


def scaled_profile(base, *, peak: float = 1.0, speed: float = 1.0, joints=JOINTS, tag: str = "",
                   rotor: bool = True, friction: bool = True) -> Path:
    """Write base with the peak torques (and no-load speeds) of `joints` times peak (speed; inf: removed),
    without its rotor inertia (rotor False) or joint friction (friction False), to results/robot_limits/
    and return the file."""
    data = base.to_dict()
    for j in JOINTS:
        a = data["actuators"][j]
        if not rotor:
            a["rotor_inertia"] = 0.0
        if not friction:
            a["viscous"] = a["coulomb"] = 0.0
    for j in joints:
        a = data["actuators"][j]
        for key, f in (("peak_torque", peak), ("no_load_speed", speed)):
            if a[key] is not None:
                a[key] = None if math.isinf(f) else a[key] * f
        if a["peak_torque"] is None:  # an unlimited peak: no torque-speed line either (it scales with the peak)
            a["no_load_speed"] = None
    data["name"] = f"{base.name}_{tag or 'x'}"
    data["description"] = f"{base.name} with peak torques x{peak:g}, no-load speeds x{speed:g} ({', '.join(joints)})"
    OUT.mkdir(parents=True, exist_ok=True)
    parts = "" if rotor and friction else "_no" + ("rotor" if not rotor else "") + ("friction" if not friction else "")
    path = OUT / f"{data['name']}_peak{peak:.4g}_speed{speed:.4g}{parts}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _walks(biped, gains, initial: str, profile: Path) -> bool:
    r = wt.simulate(biped, gains, wt.initial_state(initial), duration=10.0, robot=load_robot(profile))
    return r.status == "walking"


def _recovers(gains, initial: str, at: float, force: float, profile: Path | str) -> bool:
    spec = GaitSpec(key="g", figure="", gains="g", initial=initial, gain_set=gains,
                    initial_state=load_initial_states()[initial], robot=load_robot(profile))
    res = push_case_runs([PushCase("g", at, force)], ["joints"], 25.0, 10.0, specs={"g": spec})
    return bool(res.runs[0].recovery.recovered)


def least_factor(ok, *, tol: float = 0.01) -> tuple[float, str]:
    """The least factor f (on GRID, then bisected to `tol` relative) with ok(f); inf when none of GRID
    (nor f = inf) passes. Returns (f, a note on the grid: which factors passed)."""
    passed = [ok(f) for f in GRID]
    note = "grid " + " ".join(f"{f:g}:{'y' if p else 'n'}" for f, p in zip(GRID, passed))
    if not any(passed):
        unlimited = ok(math.inf)
        return (math.inf if unlimited else math.nan), note + f" inf:{'y' if unlimited else 'n'}"
    first = passed.index(True)
    if not all(passed[first:]):
        note += " (not monotone)"
    if first == 0:
        return GRID[0], note
    lo, hi = GRID[first - 1], GRID[first]
    while hi / lo - 1 > tol:
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi, note


def _fmt(v) -> str:
    return " ".join(f"{x:8.3g}" for x in v)


def demand(args) -> None:
    biped, gains, robot = wt.Biped.default(), wt.Gains.from_yaml(resolve_gains_path(args.gains)), load_robot(args.robot)
    r = wt.simulate(biped, gains, wt.initial_state(args.initial), duration=10.0, robot="paper")
    print(f"{args.gains} from {args.initial} in the paper's world: {r.status} ({r.reason or 'to 10 s'});"
          f" its first {args.duration:g} s against {robot.name}'s limits")
    h = headroom(r.t, r.qdot, r.u, robot=robot, t_to=args.duration)
    print("joint          " + " ".join(f"{n:>8}" for n in NAMES))
    for key, label in (("peak", "peak |u| N m"), ("rate_at_peak", "rate rad/s"), ("limit_at_peak", "limit N m"),
                       ("at_limit", "beyond s"), ("peak_scale", "peak x"), ("speed_scale", "w0 x")):
        print(f"{label:<15}{_fmt(getattr(h, key))}")


def _shipped_limits(biped, gains, robot, initial, pushes=(), window=None) -> None:
    r = wt.simulate(biped, gains, wt.initial_state(initial), duration=10.0 if not pushes else 25.0, robot=robot,
                    pushes=pushes)
    lo, hi = window if window else (0.0, r.t_end)
    hi = min(hi, r.t_end)
    h = headroom(r.t, r.qdot, r.u, robot=robot, t_from=lo, t_to=hi)
    print(f"  as shipped: {r.status} ({r.reason or 'to the end'}); at the limit over [{lo:g}, {hi:.3g}] s:"
          f" {_fmt(h.at_limit)} s ({' '.join(NAMES)}); peak |u| {_fmt(h.peak)} N m")


def _factors(ok, base) -> None:
    for kept, where in ((True, "the profile"), (False, "its limits alone (no rotor inertia, no joint friction)")):
        print(f"  least factors on {where}:")
        opts = {"rotor": kept, "friction": kept}
        rows = [("peak torques x (all)", lambda f: ok(scaled_profile(base, peak=f, tag="peak", **opts))),
                ("no-load speeds x (all)", lambda f: ok(scaled_profile(base, speed=f, tag="speed", **opts)))]
        for j in JOINTS:
            rows.append((f"{j} peak torque x",
                         lambda f, j=j: ok(scaled_profile(base, peak=f, joints=(j,), tag=j, **opts))))
        for label, fn in rows:
            f, note = least_factor(fn)
            print(f"    {label:<24} least {f:.3g}   ({note})")
    for peak, label in ((1.0, "limits as shipped"), (math.inf, "no peak torque, no line")):
        cells = []
        for rotor, friction, what in ((True, True, "inertia and friction kept"), (False, True, "no rotor inertia"),
                                      (True, False, "no joint friction"), (False, False, "neither")):
            passed = ok(scaled_profile(base, peak=peak, speed=peak, tag="parts", rotor=rotor, friction=friction))
            cells.append(f"{what}: {'yes' if passed else 'no'}")
        print(f"  {label}: " + "; ".join(cells))


def start(args) -> None:
    biped, gains, base = wt.Biped.default(), wt.Gains.from_yaml(resolve_gains_path(args.gains)), load_robot(args.robot)
    print(f"{args.gains} from {args.initial} under {base.name}: does it walk 10 s?")
    _shipped_limits(biped, gains, base, args.initial)
    _factors(lambda p: _walks(biped, gains, args.initial, p), base)
    for label, act in (("paper's world (joints)", "joints"), ("paper's world (ideal: the ground may pull)", "ideal")):
        r = wt.simulate(biped, gains, wt.initial_state(args.initial), duration=10.0, actuation=act, robot="paper")
        print(f"  {label}: {r.status} ({r.reason or 'to 10 s'})")


def push(args) -> None:
    biped, gains, base = wt.Biped.default(), wt.Gains.from_yaml(resolve_gains_path(args.gains)), load_robot(args.robot)
    print(f"{args.gains} from {args.initial}, {args.force:+g} N for 0.2 s at {args.at:g} s under {base.name}:"
          " recovered?")
    _shipped_limits(biped, gains, base, args.initial, pushes=(wt.Push(args.at, 0.2, args.force),),
                    window=(args.at, args.at + 2.2))
    _factors(lambda p: _recovers(gains, args.initial, args.at, args.force, p), base)
    paper = _recovers(gains, args.initial, args.at, args.force, "paper")
    print(f"  paper's world: {'recovered' if paper else 'not recovered'}")


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="what", required=True)
    for name in ("demand", "start", "push"):
        s = sub.add_parser(name)
        s.add_argument("--gains", required=True)
        s.add_argument("--initial", default="fig6")
        s.add_argument("--robot", default="human_scale")
        if name == "demand":
            s.add_argument("--duration", type=float, default=2.0)
        if name == "push":
            s.add_argument("--at", type=float, required=True)
            s.add_argument("--force", type=float, required=True)
    args = p.parse_args(argv)
    np.set_printoptions(precision=3)
    {"demand": demand, "start": start, "push": push}[args.what](args)


if __name__ == "__main__":
    main()
