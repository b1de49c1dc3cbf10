"""Benchmark: the same rollouts bit for bit, and the Python time per event, of two checkouts.

A change of the event handling that should not change any result (mode
selection, impacts, the rollout loop) is checked by recording a set of
rollouts with each checkout and comparing the recordings exactly
(np.array_equal on q, qdot, u, active, forces and the friction arrays; the
events' t, kind, detail and states; status, reason and every metric but the
wall time; a metric only the second recording has is a new field, named but
not counted as a difference):

    PYTHONPATH=/path/to/A/src python bench/identity.py --record results/identity/a.pkl
    PYTHONPATH=/path/to/B/src python bench/identity.py --record results/identity/b.pkl
    python bench/identity.py --compare results/identity/a.pkl results/identity/b.pkl

A rollout runs on the mode-specialized libraries that are in the cache
(`walktune.sim.kernels`), and they round differently from the generic ones
(q by 4e-11 to 8e-10 in the 10 s rollouts here): a change that renames the libraries (the
driver's C: `walktune.codegen.toolchain.DRIVER_SOURCES`) starts with none
while the other checkout may have them all. Record such a pair each on a
cache of the same state, e.g. an empty one each and only generic libraries
(WALKTUNE_CACHE=<empty folder> WALKTUNE_SPECIALIZE=0 for both records).

The set: Table II in `ideal` and tuned_efficient in `joints` from fig4 /
fig5 / fig6; v0.81 on rough:sigma=0.01,corr=0.2 seeds 1-3; tuned_efficient
with mu 0.6 (flat) and mu 0.8 (rough, seed 2) and mu 0.6 on corr=0.3 from
fig5; Table II from fig5 under human_scale and under human_scale sampled at
1 kHz; two pushes; fixed RK4 steps in both actuations; three robustness
episodes (`walktune.robustness.episodes.walk`, 40 steps each). --record
also prints each rollout's CPU time (after a warm-up run), the part of it
spent in the compiled driver's calls, and the rest per event (the event
handling in Python and the loop around the driver: the figure a change of
the event handling moves).
"""
from __future__ import annotations

import argparse
import dataclasses
import math
import pickle
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
from _timing import load_average


def _cases() -> dict[str, Any]:
    import walktune as wt
    from walktune.config import resolve_gains_path
    from walktune.ground import parse_terrain
    from walktune.robot import Sampling, load_robot
    from walktune.sim.result import Push

    biped = wt.Biped.default()
    gains = {n: wt.Gains.from_yaml(resolve_gains_path(n)) for n in ("table2", "tuned_efficient", "v0.81")}
    q = {k: wt.initial_state(k, biped) for k in ("fig4", "fig5", "fig6")}
    human = load_robot("human_scale")

    def sim(g: str, ini: str, **kw: Any) -> Any:
        kw.setdefault("duration", 10.0)
        return lambda: wt.simulate(biped, gains[g], q[ini], **kw)

    cases = {}
    for g, act in (("table2", "ideal"), ("tuned_efficient", "joints")):
        for ini in ("fig4", "fig5", "fig6"):
            cases[f"{g} {act} {ini}"] = sim(g, ini, actuation=act)
    for s in (1, 2, 3):
        cases[f"v0.81 rough seed {s}"] = sim("v0.81", "fig4", terrain=parse_terrain(f"rough:sigma=0.01,corr=0.2,seed={s}"))
    cases["tuned_efficient mu 0.6"] = sim("tuned_efficient", "fig4", friction=0.6)
    cases["tuned_efficient mu 0.8 rough"] = sim("tuned_efficient", "fig4", friction=0.8,
                                                terrain=parse_terrain("rough:sigma=0.01,corr=0.2,seed=2"))
    cases["tuned_efficient mu 0.6 rough fig5"] = sim("tuned_efficient", "fig5", friction=0.6,
                                                     terrain=parse_terrain("rough:sigma=0.01,corr=0.3,seed=1"))
    cases["table2 human_scale fig5"] = sim("table2", "fig5", robot=human)
    cases["table2 human_scale 1 kHz fig5"] = sim("table2", "fig5",
                                                 robot=dataclasses.replace(human, sampling=Sampling(rate=1000.0)))
    cases["tuned_efficient pushes"] = sim("tuned_efficient", "fig4",
                                          pushes=(Push(3.0, 0.1, 60.0, 0.0), Push(6.0, 0.2, -40.0, 10.0)))
    cases["table2 ideal push"] = sim("table2", "fig4", duration=6.0, actuation="ideal", pushes=(Push(2.0, 0.1, 80.0),))
    cases["tuned_efficient rk4 2 ms"] = sim("tuned_efficient", "fig4", duration=5.0, dt=2e-3)
    cases["table2 ideal rk4 1 ms"] = sim("table2", "fig4", duration=5.0, dt=1e-3, actuation="ideal")
    return cases


def _time_driver() -> list[float]:
    """Accumulate the CPU time (s) of the compiled driver's calls (`Workspace.run`, `run_sampled`) into the
    returned list's one entry (a timer around each call; the rollouts' arithmetic is untouched)."""
    from walktune.sim.adaptive import Workspace

    spent = [0.0]
    for name in ("run", "run_sampled"):
        fn = getattr(Workspace, name)

        def timed(*args: Any, _fn: Any = fn, **kw: Any) -> Any:
            t0 = time.process_time()
            try:
                return _fn(*args, **kw)
            finally:
                spent[0] += time.process_time() - t0

        setattr(Workspace, name, timed)
    return spent


def _record_of(r: Any) -> dict[str, Any]:
    d = {k: getattr(r, k) for k in ("status", "reason", "t_end", "t", "q", "qdot", "u", "active", "leg_states",
                                    "forces", "slip", "friction_force", "slip_velocity")}
    d["events"] = [(e.t, e.kind, e.detail, e.q, e.qdot) for e in r.events]
    d["metrics"] = {k: v for k, v in dict(r.metrics).items() if "wall" not in k}
    return d


def record(path: Path) -> None:
    import walktune as wt
    import walktune.robustness.episodes as E
    from walktune.config import resolve_gains_path

    out: dict[str, Any] = {}
    print(f"# walktune from {Path(wt.__file__).parent}; {load_average()}")
    spent = _time_driver()
    for name, run in _cases().items():
        run()  # warm-up: loads the kernels
        spent[0] = 0.0
        t0 = time.process_time()
        r = run()
        cpu = time.process_time() - t0
        out[name] = _record_of(r)
        n = max(len(r.events), 1)
        print(f"{name:34s} {r.status:8s} {len(r.events):3d} events  cpu {1e3 * cpu:7.1f} ms, of which the compiled "
              f"driver {1e3 * spent[0]:6.1f} ms; the rest {1e3 * (cpu - spent[0]) / n:.3f} ms per event")
    eps = E.make_episodes(gains=wt.Gains.from_yaml(resolve_gains_path("v0.81")), initial="fig4", episodes=3,
                          max_steps=40, seed=1, terrain="rough:sigma=0.01,corr=0.2")
    out["episodes"] = [dataclasses.astuple(E.walk(e)) for e in eps]
    print("episodes:", out["episodes"])
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as f:
        pickle.dump(out, f)
    print(f"recorded {len(out) - 1} rollouts and {len(eps)} episodes to {path}")


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and a.dtype == b.dtype
                and np.array_equal(a, b, equal_nan=True))
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a):
        return math.isnan(b)
    if isinstance(a, (list, tuple)):
        return isinstance(b, (list, tuple)) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return bool(a == b)


def compare(pa: Path, pb: Path) -> int:
    with open(pa, "rb") as f:
        a = pickle.load(f)
    with open(pb, "rb") as f:
        b = pickle.load(f)
    bad = sorted(set(a) ^ set(b))
    new: set[str] = set()
    for name in sorted(set(a) & set(b)):
        if name == "episodes":
            if not _same(a[name], b[name]):
                bad.append(name)
            continue
        for field in a[name]:
            fa, fb = a[name][field], b[name].get(field)
            if field == "metrics" and isinstance(fb, dict):  # a metric only B has is a new field, not a difference
                new |= set(fb) - set(fa)
                fb = {k: v for k, v in fb.items() if k in fa}
            if not _same(fa, fb):
                bad.append(f"{name}: {field}")
    print(f"{len(a) - 1} rollouts and the episodes compared exactly: "
          + ("identical" if not bad else f"{len(bad)} differences: " + "; ".join(bad))
          + (f" (metrics new in B, not compared: {', '.join(sorted(new))})" if new else ""))
    return 1 if bad else 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--record", type=Path, metavar="PATH", help="record the rollouts of this checkout to PATH")
    g.add_argument("--compare", type=Path, nargs=2, metavar=("A", "B"), help="compare two recordings exactly")
    args = ap.parse_args()
    if args.record:
        record(args.record)
    else:
        sys.exit(compare(*args.compare))


if __name__ == "__main__":
    main()
