"""`walktune compare A.yaml B.yaml ...`: gain sets side by side on the same scenarios."""
from __future__ import annotations

import argparse
import json
import math

from walktune.cli._common import (add_actuation_argument, add_friction_argument, add_robot_argument, check_output_dir,
                                  check_sampled_world, duration_s, friction_of, jsonable, load_robot_arg, positive_float, terrain_spec)
from walktune.cli._tuning import add_storage_argument, load_gain_argument
from walktune.errors import ConfigError

_HELP = "compare gain sets side by side on the same scenarios"
_DESCRIPTION = (
    "Simulate every gain file on the same scenarios (a walk from each initial state and, with --pushes, "
    "the paper's +-200 N, 0.2 s pushes of Fig. 11) and print their metrics side by side: status, speed, "
    "cot_positive, double support, falls, pushes survived. --out DIR also writes overlaid forward-velocity "
    "plots (DIR/velocity_<scenario>.png) and DIR/comparison.json. Example: walktune compare "
    "configs/gains/table2.yaml results/quickstart/best_gains.yaml --pushes, or by name: walktune compare table2 "
    "v0.81. A GAINS argument study:NAME[#TRIAL] "
    "reads a trial's gains from --storage (default: the best feasible trial)."
)


def _initials(text: str) -> tuple[str, ...]:
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise argparse.ArgumentTypeError(f"expected names like fig4,fig5,fig6, got {text!r}")
    return names


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `compare` subcommand."""
    parser = subparsers.add_parser("compare", help=_HELP, description=_DESCRIPTION)
    parser.add_argument("gains", nargs="+", metavar="GAINS.yaml",
                        help="gain files, packaged sets by name (table2, tuned_efficient, v0.81, ...) or"
                             " study:NAME[#TRIAL], to compare")
    parser.add_argument("--scenarios", type=_initials, default=("fig4", "fig5", "fig6"), metavar="NAMES",
                        help="initial states, comma-separated (default: fig4,fig5,fig6)")
    parser.add_argument("--pushes", action="store_true",
                        help="also the forward and backward 200 N, 0.2 s pushes of Fig. 11 from each state"
                             " (at 4 s from fig4, 5.1 s from fig5, 5.8 s from fig6)")
    parser.add_argument("--duration", type=duration_s, default=10.0, metavar="S",
                        help="simulated time of every scenario, s (default: 10)")
    add_actuation_argument(parser, help="actuation mode of the rollouts (default: joints)")
    parser.add_argument("--target-speed", type=positive_float, default=None, metavar="V",
                        help="m/s: also report the mean speed error from V")
    parser.add_argument("--stability", action="store_true",
                        help="also floquet_max and the forward/backward push margins of each gain set (walktune"
                             " stability's analysis on the first scenario; about 30 s per gain set)")
    parser.add_argument("--terrain", type=terrain_spec, default=None, metavar="SPEC",
                        help="the ground of every scenario: flat, slope:DEG, steps:H1@X1,..., rough:sigma=S,corr=L,"
                             "seed=N (see docs/ground.md; default: flat)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    add_robot_argument(parser)
    add_friction_argument(parser)
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="write DIR/velocity_<scenario>.png and DIR/comparison.json")
    add_storage_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import atomic_write, did_you_mean, load_initial_states
    from walktune.tuning.compare import (
        comparison_json,
        comparison_scenarios,
        format_comparison,
        plot_velocities,
        run_comparison,
    )

    known = load_initial_states()
    for name in args.scenarios:
        if name not in known:
            raise ConfigError(f"--scenarios {name!r}: unknown initial state; known: {', '.join(known)}"
                              + did_you_mean(name, known))
    out = check_output_dir(args.out) if args.out else None

    loaded = [load_gain_argument(p, args.storage, rollout=args.rollout) for p in args.gains]
    labels = [label for label, _ in loaded]
    if len(set(labels)) != len(labels):
        labels = list(args.gains)
    gain_sets = [(label, gains) for label, (_, gains) in zip(labels, loaded)]
    robot = load_robot_arg(args, (args.actuation,))
    check_sampled_world(robot, terrain=args.terrain)
    if robot is not None and args.stability:
        raise ConfigError(f"--robot {args.robot} --stability: the stability scores are not computed on a robot "
                          "profile yet; run walktune stability --robot for one gait")
    if math.isfinite(friction_of(args, robot)) and args.stability:
        raise ConfigError(f"--friction {friction_of(args, robot):g} --stability: the stability scores are not computed"
                          " with Coulomb friction yet; run walktune stability --friction for one gait")
    scenarios = comparison_scenarios(args.scenarios, pushes=args.pushes, duration=args.duration,
                                     terrain=args.terrain.spec if args.terrain is not None else "", robot=robot,
                                     friction=args.friction)

    runs = run_comparison(gain_sets, scenarios, actuation=args.actuation, target_speed=args.target_speed,
                          stability=args.stability, rollout=args.rollout)
    data = jsonable(comparison_json(runs, scenarios))
    data["actuation"] = args.actuation
    if robot is not None:
        data["robot"] = robot.name
    if math.isfinite(friction_of(args, robot)):
        data["friction"] = friction_of(args, robot)
    if out is not None:
        paths = plot_velocities(runs, scenarios, out)
        with atomic_write(out / "comparison.json") as handle:
            json.dump(data, handle, indent=1)
    if args.json:
        print(json.dumps(data))
    else:
        print(f"{args.actuation} mode, {args.duration:g} s per scenario")
        print(format_comparison(runs, scenarios))
        if out is not None:
            print(f"wrote {out}/comparison.json and {len(paths)} velocity plot(s)")
    return 0
