"""`walktune sweep`: the speed range over a grid of gains (experiment 6 alone)."""
from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from typing import Any

from walktune.cli._common import (add_gait_arguments, exit_on_raised, jsonable, load_gait, modes_of, terrain_spec,
                                  worker_count)
from walktune.errors import ConfigError

log = logging.getLogger(__name__)

_HELP = "sweep gains over a grid and report the range of speeds that walk stably"
_DESCRIPTION = (
    "Run a gait at every point of a grid of gains (the product of the --grid axes) and report each point's "
    "speed and its verdict with the reason: stable (walks the whole run, stride spread at the right heel strikes "
    "over the second half, or [5, 10] s, at most 0.05), or rejected because the spread is too large, there are "
    "too few strides in that window, the gait stalled, or it fell; then the range of stable speeds and how many "
    "points were rejected, and why. Example: walktune sweep --grid "
    "k_d2@1=400:1200:100 --grid th_b=80:95:2.5. Names are the flat gain names (th_b, k_d2@1, ...; angles in "
    "degrees); NAME+NAME=... sets several together (k_d4@1+k_d4@2=5:40:5). Exit status 0, 1 when a run raised"
    " (an error, never a fall), 2 for bad input."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `sweep` subcommand."""
    parser = subparsers.add_parser("sweep", help=_HELP, description=_DESCRIPTION)
    add_gait_arguments(parser, sim_duration=10.0)
    parser.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:STEP",
                        help="an axis of the grid (repeatable): NAME=START:STOP:STEP or NAME=V1,V2,...")
    parser.add_argument("--workers", type=worker_count, default=2, metavar="N", help="processes (default: 2)")
    parser.add_argument("--terrain", type=terrain_spec, default=None, metavar="SPEC",
                        help="the ground of every run: flat, slope:DEG (a geometric slope), steps:H1@X1,...,"
                             " rough:sigma=S,corr=L,seed=N (see docs/ground.md; default: flat)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate, simulate, report; returns the exit status."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    from walktune.experiments.speed_range import MAX_GRID_POINTS as MAX_POINTS
    from walktune.experiments.speed_range import Sweep, parse_grid, run_speed_range

    if not args.grid:
        raise ConfigError("--grid: give at least one axis, e.g. --grid k_d2@1=400:1200:100")
    axes = []
    for text in args.grid:
        try:
            axes.append(parse_grid(text))
        except ValueError as exc:
            raise ConfigError(f"--grid {exc}") from None

    n = math.prod(len(values) for _, _, values in axes)  # counted, not built: 2000 x 2000 is refused at once
    if n > MAX_POINTS:
        raise ConfigError(f"--grid: {n} points; at most {MAX_POINTS} (use coarser steps)")
    sweep = Sweep(" x ".join(a[0] for a in axes), tuple(axes))
    spec = load_gait(args)
    for point in sweep.points()[:1]:
        load_gains_check(spec, point)  # bad names fail here, before any rollout

    res = run_speed_range(modes_of(args), (sweep,), spec, args.sim_duration, workers=args.workers,
                          progress=not args.json, terrain=args.terrain)
    rows: list[dict[str, Any]] = [{"mode": p.mode, **p.values, "status": p.summary.status, "speed": p.summary.metric("speed"),
             "stride_spread": p.summary.metric("stride_spread"), "stable": p.stable, "verdict": p.kind,
             "reason": p.reason} for p in res.points]
    ranges = {m: res.speed_range(m) for m in res.modes}
    rejected = {m: res.rejections(m) for m in res.modes}
    ground = args.terrain.spec if args.terrain is not None else "flat"
    data = {"gait": spec.label, "terrain": ground, "points": rows, "range": ranges, "rejected": rejected}
    if math.isfinite(spec.ground_friction()):
        data["friction"] = spec.ground_friction()
    text = json.dumps(jsonable(data), allow_nan=False)
    if args.json:
        print(text)
    else:
        names = [name for _, names, _ in sweep.axes for name in names[:1]]
        for r in rows:
            values = ", ".join(f"{k} {r[k]:g}" for k in names)
            speed = f"{_g(r['speed'])} m/s, " if r["status"] == "walking" else ""
            print(f"  {r['mode']:6s} {values}: {speed}{r['verdict']} ({r['reason']})")
        for m, (lo, hi) in ranges.items():
            print(summary_line(spec.label, m, res.counts(m), (lo, hi), rejected[m]))
    sys.stdout.flush()
    return exit_on_raised([(f"{p.mode} " + ", ".join(f"{k} {v:g}" for k, v in p.values.items()), p.summary)
                           for p in res.points])


def summary_line(label: str, mode: str, counts: tuple[int, int], speeds: tuple[float, float],
                 rejected: dict[str, int]) -> str:
    """'GAIT (MODE): stable speeds 0.62-0.93 m/s (5 of 12 points); 4 walked but were rejected (3 spread too
    large, 1 too few strides), 2 fell, 1 stalled'."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    from walktune.experiments.speed_range import REJECTIONS

    stable, total = counts
    lo, hi = speeds
    head = (f"{label} ({mode}): stable speeds {_g(lo)}-{_g(hi)} m/s" if stable else
            f"{label} ({mode}): no stable speed")
    parts = [f"{head} ({stable} of {total} points)"]
    walked = {k: rejected.get(k, 0) for k in REJECTIONS[:2] if rejected.get(k, 0)}
    if walked:
        why = ", ".join(f"{n} {k}" for k, n in walked.items())
        n = sum(walked.values())
        parts.append(f"{n} walked but {'was' if n == 1 else 'were'} rejected ({why})")
    parts += [f"{rejected[k]} {k}" for k in REJECTIONS[2:] if rejected.get(k, 0)]
    return "; ".join(parts[:2]) + "".join(f", {p}" for p in parts[2:])


def load_gains_check(spec, values) -> None:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.experiments.gaits import load_gains

    load_gains(spec).with_values(values, source="--grid")


def _g(x: float) -> str:
    return f"{x:.3g}" if math.isfinite(x) else "n/a"
