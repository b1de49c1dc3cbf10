"""Benchmark: the cost of `walktune robustness`, and MFPT against the terrain's roughness.

Prints, in one run:
- the wall time of 10^4 steps of one gait with 2 workers (--episodes x
  --max-steps, default 10 x 1000; target: at most 2 minutes), through the
  same code as the command (`walktune.robustness.episodes.run_episodes`),
  on --terrain (default rough:sigma=0.01,corr=0.2 when this build has
  terrain, flat otherwise) with --robot;
- MFPT and its 95 % lower bound against the terrain's sigma, 5 / 10 / 20 mm
  (rough:sigma=S,corr=0.2), on the same gait, and whether it does not rise
  as sigma grows (the check: each sigma's 95 % interval must reach below the
  previous one's upper end, i.e. no significant rise); without terrain in
  this build, the same curve against the controller's model error (Fig. 12's
  relative sigma 0.05 / 0.1 / 0.2), said so in the output.

    python bench/robustness.py [--gains v0.81] [--robot human_scale] [--workers 2]
        [--episodes 10] [--max-steps 1000] [--curve-episodes 20] [--curve-steps 300]
        [--start walking|rest] [--chunk S] [--profile [--profile-steps 300]]
    python bench/robustness.py --library [--robot human_scale] [--terrain SPEC] [--model-error 0.1]
        [--episodes 20] [--max-steps 300] [--plot docs/robustness/cot_total_vs_mfpt.png]

--library instead measures Table II (in `ideal`: in `joints` it falls
from rest) and every entry of the speed library (configs/gains/speeds/) on
the same draws: MFPT, its 95 % lower bound, cot_positive and cot_total (of
a 10 s rollout from fig4 under the profile), prints the table and plots
cot_total against MFPT on a log scale (the lower bound where nothing fell).
--reports DIR ... makes the same table and plot from the reports of
`walktune robustness --out DIR` runs (their gains, actuation and profile).

--start (default walking) and --chunk (s of one rollout of an episode's
chain, default the command's `CHUNK`) give the figures of other settings:
`--start rest --chunk 20` is the command before episodes started on the gait.
Beside the wall time the cost line prints the CPU time of this process and of
its workers (getrusage of the children, reaped when the pool shuts down) and
the CPU per attempted step: on a shared machine the wall time is inflated by
its load (printed beside it), the CPU time much less.

--profile first profiles one episode in this process (cProfile,
--profile-steps steps on --terrain) and prints where its time goes: the compiled
Dormand-Prince driver, the event handling in Python (mode selection,
impacts), the start (the settle walk of a walking start, computed once per
process; the start-up is inside the walk for a start from rest), a rollout's
set-up and result assembly, and the rest; the same episode's CPU time
without the profiler (cProfile's overhead is per Python call, so the shares
it prints overstate the Python side: unprofiled, the compiled driver is about
60 % of an episode on rough ground); and how long a fresh worker
process takes to import walktune and walk a first one-step episode (the
pool's start-up, paid once per worker).
"""
from __future__ import annotations

import argparse
import math
import os
import resource
import subprocess
import sys
import time

from walktune.config import resolve_gains_path
from walktune.controller.gains import Gains
import walktune.robustness.episodes as episodes_module
from walktune.robustness.episodes import make_episodes, run_episodes
from walktune.robustness.report import summarize
from _timing import load_average


def _cpu() -> float:
    """s of CPU of this process and of its reaped children."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _run(gains, args, *, episodes: int, max_steps: int, terrain: str, model_sigma: float = 0.0, seed: int = 0,
         actuation: str = "joints"):
    eps = make_episodes(gains=gains, initial="fig4", episodes=episodes, max_steps=max_steps, seed=seed,
                        terrain=terrain, robot=args.robot, model_sigma=model_sigma, actuation=actuation,
                        start=args.start, chunk=args.chunk)
    t0, c0 = time.perf_counter(), _cpu()
    results = list(run_episodes(eps, workers=args.workers))
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    out = summarize(results, requested=episodes, wall_time=wall)
    out["cpu_time"] = cpu
    return out


_WORKER = ("import time; t = time.process_time(); import walktune.robustness.episodes as E;"
           " from walktune.config import resolve_gains_path; from walktune.controller.gains import Gains;"
           " g = Gains.from_yaml(resolve_gains_path({gains!r})); t1 = time.process_time();"
           " E.walk(E.make_episodes(gains=g, initial='fig4', episodes=1, max_steps=1, seed=0, start={start!r})[0]);"
           " print(t1 - t, time.process_time() - t1)")


def _profile(gains, args, terrain: str) -> None:
    """Where one episode's time goes (module docstring)."""
    import cProfile
    import pstats

    [ep] = make_episodes(gains=gains, initial="fig4", episodes=1, max_steps=args.profile_steps, seed=0,
                         terrain=terrain, robot=args.robot, start=args.start, chunk=args.chunk)
    episodes_module.walk(make_episodes(gains=gains, initial="fig4", episodes=1, max_steps=1, seed=1, terrain=terrain,
                                       start="rest")[0])  # kernels loaded: not the episode's cost
    t0 = time.process_time()
    import scipy.optimize  # noqa: F401  (placing a walking start on rough ground: once per process)

    t_scipy = time.process_time() - t0
    t0 = time.process_time()  # CPU time: the machine's load counts less
    if args.start == "walking":
        episodes_module.episode_start(ep)
    t_start = time.process_time() - t0
    prof = cProfile.Profile(time.process_time)
    prof.enable()
    result = episodes_module.walk(ep)
    prof.disable()
    total = time.process_time() - t0
    stats = pstats.Stats(prof).stats  # type: ignore[attr-defined]

    def cum(path_end: str, name: str) -> float:
        return sum(v[3] for (f, _, n), v in stats.items() if f.endswith(path_end) and n == name)

    driver = sum(v[2] for (f, _, n), v in stats.items() if f.endswith("sim/adaptive.py") and n in ("run", "run_sampled"))
    handle = cum("sim/events.py", "handle")
    loop = cum("sim/rollout.py", "_loop")
    rollouts = cum("sim/simulator.py", "simulate")
    walked = cum("robustness/episodes.py", "_walk")
    steps = result.steps + result.fell
    print(f"profile: one episode of {args.gains} on {terrain}, start {args.start}, {args.chunk:g} s chunks:"
          f" {steps} steps attempted ({result.cause or 'censored'}), {result.rollouts} rollouts, {total:.2f} s of CPU"
          f" ({1000 * total / max(steps, 1):.1f} ms per step) under cProfile; {load_average()}")
    t0 = time.process_time()
    episodes_module.walk(ep)  # the same episode without the profiler (which inflates Python's share)
    bare = time.process_time() - t0
    print(f"  the same episode without cProfile: {bare:.2f} s of CPU ({1000 * bare / max(steps, 1):.1f} ms per step)")
    rows = [("compiled DP5 driver (sim/adaptive.py run)", driver),
            ("event handling in Python (mode selection, impacts: sim/events.py Switching.handle)", handle),
            ("the rest of the adaptive loop (guards' arming, kernel look-ups, recording)", loop - driver - handle),
            ("a rollout's set-up and result assembly (simulate minus its loop)", rollouts - loop),
            ("the episode around its rollouts (terrain, profile, step counting)", walked - rollouts),
            (f"the start ({'the settle walk, once per process, not profiled' if args.start == 'walking' else 'in the walk'})",
             t_start)]
    for label, sec in rows:
        print(f"  {label}: {sec:.2f} s ({100 * sec / total:.0f} %)")
    print(f"  once per process, before: scipy.optimize's import (placing a walking start on rough ground)"
          f" {t_scipy:.2f} s")
    code = _WORKER.format(gains=args.gains, start=args.start)
    t0 = time.perf_counter()
    got = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=os.environ)
    imp, first = (float(x) for x in got.stdout.split()[-2:])
    print(f"  a fresh worker: {time.perf_counter() - t0:.2f} s wall to start, of which CPU: import {imp:.2f} s and a first"
          f" one-step episode {first:.2f} s (kernels loaded{', the settle walk' if args.start == 'walking' else ''})"
          f" (wall times, load {load_average()})")


def _fmt(x) -> str:
    return "unbounded" if x is None or (isinstance(x, float) and math.isinf(x)) else f"{x:.4g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gains", default="v0.81")
    ap.add_argument("--robot", default=None)
    ap.add_argument("--terrain", default=None)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--max-steps", type=int, default=1000)
    ap.add_argument("--curve-episodes", type=int, default=20)
    ap.add_argument("--curve-steps", type=int, default=300)
    ap.add_argument("--no-curve", action="store_true")
    ap.add_argument("--library", action="store_true")
    ap.add_argument("--model-error", type=float, default=0.0)
    ap.add_argument("--plot", default="results/robustness/cot_total_vs_mfpt.png")
    ap.add_argument("--start", choices=("walking", "rest"), default="walking")
    ap.add_argument("--chunk", type=float, default=episodes_module.CHUNK)
    ap.add_argument("--profile", action="store_true")
    ap.add_argument("--profile-steps", type=int, default=300)
    ap.add_argument("--reports", nargs="+", default=None, metavar="DIR",
                    help="--library from these `walktune robustness --out DIR` reports instead of running")
    args = ap.parse_args()

    gains = Gains.from_yaml(resolve_gains_path(args.gains))
    terrain = args.terrain or "rough:sigma=0.01,corr=0.2"
    if args.library or args.reports:
        return _library(args, terrain)
    print(f"# {args.gains} from fig4 ({args.start} start, {args.chunk:g} s chunks), robot {args.robot or 'none'},"
          f" {args.workers} workers; {load_average()}")
    if args.profile:
        _profile(gains, args, terrain)

    r = _run(gains, args, episodes=args.episodes, max_steps=args.max_steps, terrain=terrain)
    print(f"cost: {r['steps_total']} steps ({r['episodes_done']} episodes of at most {args.max_steps}) on {terrain}:"
          f" {r['wall_time']:.1f} s wall [target 120 s for 10^4 steps], {r['cpu_time']:.1f} s CPU"
          f" ({1000 * r['cpu_time'] / max(r['steps_total'] + r['falls'], 1):.1f} ms per step), {r['falls']} falls,"
          f" MFPT {_fmt(r['mfpt'])}, lower95 {_fmt(r['mfpt_lower95'])}; {load_average()}")
    if args.no_curve:
        return
    axis, values = "terrain sigma (m)", (0.005, 0.01, 0.02)
    runs = [_run(gains, args, episodes=args.curve_episodes, max_steps=args.curve_steps,
                 terrain=f"rough:sigma={s:g},corr=0.2") for s in values]
    print(f"| {axis} | episodes | steps | falls | fall rate [95 %] | MFPT | MFPT lower95 | wall s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for s, r in zip(values, runs):
        lo, hi = r["fall_rate_ci95"]
        print(f"| {s:g} | {r['episodes_done']} | {r['steps_total']} | {r['falls']} | {_fmt(r['fall_rate'])}"
              f" [{_fmt(lo)}, {_fmt(hi)}] | {_fmt(r['mfpt'])} | {_fmt(r['mfpt_lower95'])} | {r['wall_time']:.1f} |")
    # monotone: the fall rate does not drop significantly as sigma grows
    ok = all(b["fall_rate_ci95"][1] >= a["fall_rate_ci95"][0] for a, b in zip(runs, runs[1:]))
    point = all((b["fall_rate"] or 0.0) >= (a["fall_rate"] or 0.0) for a, b in zip(runs, runs[1:]))
    print(f"monotone (no significant rise of MFPT with sigma): {'yes' if ok else 'NO'};"
          f" point estimates non-increasing: {'yes' if point else 'no'}")


def _cot(gains, robot: str | None, actuation: str) -> tuple[float, float]:
    """(cot_positive, cot_total) of a 10 s rollout from fig4 under the profile (NaN when it falls)."""
    import walktune

    biped = walktune.Biped.default()
    res = walktune.simulate(biped, gains, walktune.initial_state("fig4", biped), duration=10.0,
                            actuation=actuation, robot=robot)
    m = res.metrics
    return float(m.get("cot_positive", math.nan)), float(m.get("cot_total", math.nan))


def _library(args, terrain: str) -> None:
    """Table II and the speed library, measured now (--library) or read from `walktune robustness
    --out DIR` reports (--reports DIR ...); the table and the plot."""
    import json
    from pathlib import Path

    from walktune.config.paths import repo_configs_dir

    rows = []
    if args.reports:
        for d in args.reports:
            path = Path(d) / "robustness.json" if Path(d).is_dir() else Path(d)
            r = json.loads(path.read_text())
            gains = Gains.from_yaml(resolve_gains_path(r["gains"]))
            # a gain set measured twice: the second one's label says how long
            label = r["gains"] + (f" ({r['episodes_done']} x {r['max_steps']})" if r["gains"] in
                                  [row[0].split(" ")[0] for row in rows] else "")
            rows.append((label, r["actuation"], r, *_cot(gains, r.get("robot"), r["actuation"])))
        terrain = rows[0][2]["terrain"] if rows else terrain
        robot = rows[0][2].get("robot") if rows else args.robot
        print(f"# from {len(rows)} reports of `walktune robustness` on {terrain}, robot {robot or 'none'}; {load_average()}")
    else:
        entries = [("table2", "ideal", resolve_gains_path("table2"))]
        entries += [(p.stem, "joints", p) for p in sorted((repo_configs_dir() / "gains" / "speeds").glob("v*.yaml"))]
        print(f"# on {terrain}, robot {args.robot or 'none'}, model error {args.model_error:g}, {args.episodes}"
              f" episodes of at most {args.max_steps} steps each (the same draws for every gait); {load_average()}")
        for name, actuation, path in entries:
            gains = Gains.from_yaml(path)
            r = _run(gains, args, episodes=args.episodes, max_steps=args.max_steps, terrain=terrain,
                     model_sigma=args.model_error, actuation=actuation)
            rows.append((name, actuation, r, *_cot(gains, args.robot, actuation)))
        robot = args.robot
    print("| gains | actuation | episodes | falls | steps | MFPT | MFPT lower95 | cot_positive | cot_total | wall s |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, actuation, r, cot_p, cot_t in rows:
        print(f"| {name} | {actuation} | {r['episodes_done']} | {r['falls']} | {r['steps_total']} | {_fmt(r['mfpt'])} |"
              f" {_fmt(r['mfpt_lower95'])} | {cot_p:.4f} | {cot_t:.4f} | {r['wall_time']:.1f} |", flush=True)
    _plot([(name, r, cot_p, cot_t) for name, _, r, cot_p, cot_t in rows], args.plot,
          f"{terrain}, robot {robot or 'none'}, model error {args.model_error:g}")


def _plot(rows, out: str, title: str) -> None:
    """cot_total (cot_positive where it is NaN) against MFPT, log scale; the lower bound where nothing fell."""
    from pathlib import Path

    from walktune.plots import _figure, _save

    fig = _figure((6.5, 4.5))
    ax = fig.add_subplot(1, 1, 1)
    for name, r, cot_p, cot_t in rows:
        y = cot_t if math.isfinite(cot_t) else cot_p
        x = r["mfpt"] if r["mfpt"] is not None else r["mfpt_lower95"]
        if not (math.isfinite(y) and x):
            continue
        bounded = r["mfpt"] is None
        ax.errorbar([x], [y], xerr=[[x - r["mfpt_lower95"]], [0.0]] if not bounded else None,
                    fmt=">" if bounded else "o", color="tab:red" if name == "table2" else "tab:blue", capsize=3)
        ax.annotate(name, (x, y), textcoords="offset points", xytext=(4, 4), fontsize=8)
    ax.set_xscale("log")
    from matplotlib.ticker import NullFormatter

    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("MFPT, steps (> : lower bound where nothing fell; bar: to the 95 % lower bound)")
    ax.set_ylabel("cot_total" if any(math.isfinite(c) for *_, c in rows) else "cot_positive")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    Path(out).parent.mkdir(parents=True, exist_ok=True)
    print(f"plot: {_save(fig, out, dpi=100)}")


if __name__ == "__main__":
    main()
