"""`walktune push`: one push on a walking gait, judged against the same gait unpushed."""
from __future__ import annotations

import argparse
import json
import logging
import math
import sys

from walktune.cli._common import (
    DeprecatedAlias,
    add_gait_arguments,
    check_output_dir,
    exit_on_raised,
    finite_float,
    load_gait,
    modes_of,
    positive_float,
    terrain_spec,
    worker_count,
)
from walktune.cli._common import jsonable
from walktune.errors import ConfigError

log = logging.getLogger(__name__)

_HELP = "push a walking biped (Fig. 11) and tell whether it recovered"
_DESCRIPTION = (
    "Simulate a gait with a horizontal force on the torso's centre of mass over [AT, AT + PUSH_DURATION] s, and the "
    "same gait unpushed, for --sim-duration s. Recovered: no fall, and periodic again over the last --window s "
    "(stride spread at the right heel strikes at most max(0.05, 3 x the unpushed run's)). Example (the paper's "
    "normal gait): walktune push --gains configs/gains/table2.yaml --initial fig4 --force 200 --push-duration 0.2 "
    "--at 4. Exit status 0 when the runs were carried out (whatever the verdict), 1 when one raised (an error,"
    " never a fall), 2 for bad input."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `push` subcommand."""
    parser = subparsers.add_parser("push", help=_HELP, description=_DESCRIPTION)
    add_gait_arguments(parser, sim_duration=25.0)
    parser.add_argument("--force", type=finite_float, default=200.0, metavar="N",
                        help="horizontal force, N: positive pushes forward, negative backward (default: 200)")
    parser.add_argument("--push-duration", type=positive_float, default=0.2, metavar="S",
                        help="how long the force acts, s (default: 0.2)")
    parser.add_argument("--duration", dest="push_duration", type=positive_float, action=DeprecatedAlias,
                        new="--push-duration", metavar="S", help="deprecated spelling of --push-duration")
    parser.add_argument("--at", type=finite_float, default=4.0, metavar="S",
                        help="when the force starts, s (default: 4)")
    parser.add_argument("--both-directions", action="store_true",
                        help="also push with the opposite force (forward and backward, as in Fig. 11)")
    parser.add_argument("--window", type=positive_float, default=10.0, metavar="S",
                        help="recovery is judged over the last S seconds of the run (default: 10)")
    parser.add_argument("--workers", type=worker_count, default=2, metavar="N", help="processes (default: 2)")
    parser.add_argument("--terrain", type=terrain_spec, default=None, metavar="SPEC",
                        help="the ground of every run: flat, slope:DEG, steps:H1@X1,..., rough:sigma=S,corr=L,seed=N"
                             " (see docs/ground.md; default: flat)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="also write DIR/push.png (forward speed of the runs) and DIR/push.json")
    parser.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    if args.force == 0:
        raise ConfigError("--force 0: expected a nonzero force in N (positive forward, negative backward)")
    if args.at < 0:
        raise ConfigError(f"--at {args.at:g}: the push cannot start before t = 0")
    if args.at + args.push_duration >= args.sim_duration:
        raise ConfigError(f"--at {args.at:g} --push-duration {args.push_duration:g}: the push must end before"
                          f" --sim-duration {args.sim_duration:g}")
    if args.window > args.sim_duration - args.at - args.push_duration:
        raise ConfigError(f"--window {args.window:g}: the recovery window must start after the push ends"
                          f" (at most {args.sim_duration - args.at - args.push_duration:g} s here)")


def run(args: argparse.Namespace) -> int:
    """Validate, simulate, report; returns the exit status."""
    _check(args)
    spec = load_gait(args)
    out = check_output_dir(args.out) if args.out else None

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    from walktune.experiments.pushes import PushCase, push_case_runs, speed_change

    forces = (args.force, -args.force) if args.both_directions else (args.force,)
    cases = [PushCase("custom", args.at, f, args.push_duration) for f in forces]
    res = push_case_runs(cases, modes_of(args), args.sim_duration, args.window, workers=args.workers,
                         progress=not args.json, specs={"custom": spec}, keep="coarse", terrain=args.terrain)
    t_from = args.sim_duration - args.window
    slipping = math.isfinite(spec.ground_friction())
    rows = []
    for r in res.runs:
        ref = res.references[("custom", r.mode)]
        rows.append({
            "mode": r.mode, "force": r.case.fx, "at": r.case.t, "duration": r.case.duration,
            "impulse": r.case.impulse, "status": r.summary.status, "reason": r.summary.reason,
            "recovered": r.recovery.recovered, "spread": r.recovery.spread,
            "reference_status": ref.status, "reference_spread": r.recovery.reference_spread,
            "threshold": r.recovery.threshold, "window": [t_from, args.sim_duration],
            "speed_change": speed_change(r, ref, t_from, args.sim_duration), "why_not": r.recovery.reason,
        })
        if slipping:  # m, both feet, the whole run (pushed and unpushed)
            rows[-1]["slip_distance"] = sum(r.summary.metrics.get("slip_distance", (0.0, 0.0)))
            rows[-1]["reference_slip_distance"] = sum(ref.metrics.get("slip_distance", (0.0, 0.0)))

    ground = args.terrain.spec if args.terrain is not None else "flat"
    data = {"gait": spec.label, "terrain": ground, "runs": rows}
    if math.isfinite(spec.ground_friction()):
        data["friction"] = spec.ground_friction()
    text = json.dumps(jsonable(data), allow_nan=False)
    if out is not None:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
        from walktune.config import write_text_atomic
        from walktune.experiments.figures import pushes_figures

        write_text_atomic(out / "push.json", text + "\n")
        for p in pushes_figures(res, out):
            p.replace(out / ("push.png" if len(res.modes) == 1 else f"push_{p.stem.rsplit('_', 1)[-1]}.png"))
    if args.json:
        print(text)
    else:
        print(f"{spec.label}: push on the torso CoM, judged over [{t_from:g}, {args.sim_duration:g}] s")
        for row in rows:
            verdict = "recovered" if row["recovered"] else f"NOT recovered ({row['why_not']})"
            print(f"  {row['mode']:6s} {row['force']:+g} N at {row['at']:g} s for {row['duration']:g} s "
                  f"(impulse {row['impulse']:+g} N s): {row['status']}, {verdict}; stride spread "
                  f"{_g(row['spread'])} (unpushed {_g(row['reference_spread'])}, {row['reference_status']}; "
                  f"allowed {_g(row['threshold'])}; m, rad, m/s, rad/s mixed); speed change "
                  f"{_g(row['speed_change'])} m/s" + (f"; feet slid {row['slip_distance']:.3f} m (unpushed"
                                                      f" {row['reference_slip_distance']:.3f} m)" if slipping else ""))
    sys.stdout.flush()
    return exit_on_raised([(f"{r.mode} {r.case.fx:+g} N at {r.case.t:g} s", r.summary) for r in res.runs]
                          + [(f"{mode} unpushed", ref) for (_, mode), ref in res.references.items()])


def _g(x: float) -> str:
    return f"{x:.3g}" if isinstance(x, float) and math.isfinite(x) else "n/a"
