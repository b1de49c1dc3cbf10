"""`walktune robustness`: how many steps a gait walks before it falls, on randomised ground with a
randomised controller (the mean first-passage time)."""
from __future__ import annotations

import argparse
import json
import sys
import time

from walktune.cli._common import (
    jsonable,
    resolve_initial,
    _add_gains_and_initial,
    add_friction_argument,
    check_output_dir,
    check_sampled_world,
    friction_of,
    nonnegative_float,
    positive_int,
    seed_int,
    worker_count,
)
from walktune.errors import ConfigError, SimulationError

_HELP = "walk episodes on randomised terrain until they fall or reach K steps; fall rate and MFPT"
_DESCRIPTION = (
    "Run EPISODES episodes of a gait: each walks from a walking start (the gait settled on flat ground from the "
    "initial state, placed on the terrain; --start rest: from the initial state at rest) on its own terrain draw, "
    "with its own "
    "sensor-noise draw of the robot profile (and, with --model-error, its own draw of the controller's model "
    "error of Fig. 12), until it falls or has taken MAX_STEPS steps (a step: a foot landing ahead of the other one). Episode i draws from "
    "numpy's SeedSequence(SEED).spawn child i, so the episodes are the same whatever --workers. Reports the steps "
    "of each episode, the falls and their causes, the fall rate per step (falls / steps attempted, the "
    "maximum-likelihood estimate of the censored episodes) with its exact 95 % interval (Clopper-Pearson), the "
    "mean first-passage time MFPT = 1 / rate and its 95 % lower bound (about steps / 3 when nothing fell). "
    "Ctrl-C prints what was measured so far, marked incomplete (exit 130). Example: walktune robustness "
    "--gains v0.81 --terrain rough:sigma=0.01,corr=0.2 --episodes 20 --max-steps 500 --seed 0 --workers 2. "
    "Exit status 0 when the episodes ran, 1 when one raised (an error, never a fall), 2 for bad input, 130 "
    "interrupted."
)

#: The most episodes and the longest episode of one command.
MAX_EPISODES = 100_000
MAX_STEPS = 10_000_000


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `robustness` subcommand."""
    parser = subparsers.add_parser("robustness", help=_HELP, description=_DESCRIPTION)
    _add_gains_and_initial(parser, "run")
    parser.add_argument("--actuation", choices=("joints", "ideal"), default="joints",
                        help="joints: torques u of eq. (15) drive the joints; ideal: Q_d drives the model"
                             " (default: joints)")
    parser.add_argument("--robot", metavar="PROFILE", default=None,
                        help="robot profile: a name (paper, human_scale) or a YAML file (default: none, the"
                             " paper's perfect controller)")
    parser.add_argument("--terrain", metavar="SPEC", default="flat",
                        help="terrain of the episodes: flat, or rough:sigma=S,corr=L without seed= (each episode"
                             " draws its own, seeded from --seed) (default: flat)")
    add_friction_argument(parser)
    parser.add_argument("--start", choices=("walking", "rest"), default="walking",
                        help="walking: each episode starts on the gait, settled 20 s on flat ground from the initial"
                             " state (the mean first-passage time of the gait); rest: from the initial state at rest"
                             " (the start-up counts) (default: walking)")
    parser.add_argument("--episodes", type=positive_int, default=20, metavar="N", help="episodes (default: 20)")
    parser.add_argument("--max-steps", type=positive_int, default=1000, metavar="K",
                        help="steps after which an episode stops, censored (default: 1000)")
    parser.add_argument("--seed", type=seed_int, default=0, metavar="N", help="seed of the draws (default: 0)")
    parser.add_argument("--model-error", type=nonnegative_float, default=0.0, metavar="SIGMA",
                        help="relative model error of the controller's M and A (Fig. 12), drawn per episode"
                             " (default: 0, the exact model)")
    parser.add_argument("--workers", type=worker_count, default=1, metavar="N", help="processes (default: 1)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="also write DIR/robustness.json and DIR/survival.png")
    parser.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate, run the episodes, report; returns the exit status."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import is_bare_name, resolve_gains_path
    from walktune.controller.gains import Gains

    if args.episodes > MAX_EPISODES:
        raise ConfigError(f"--episodes {args.episodes}: expected at most {MAX_EPISODES}")
    if args.max_steps > MAX_STEPS:
        raise ConfigError(f"--max-steps {args.max_steps}: expected at most {MAX_STEPS}")
    if args.model_error > 1.0:
        raise ConfigError(f"--model-error {args.model_error:g}: expected at most 1 (a relative error of 100 %)")
    gains_path = resolve_gains_path(args.gains if args.gains is not None else "v0.81")
    gains = Gains.from_yaml(gains_path)
    # the gait's name in the report: a packaged set by the name given (robot_v0.81 is speeds_robot/v0.81.yaml)
    label = args.gains if args.gains is not None and is_bare_name(args.gains) else gains_path.stem
    initial, _ = resolve_initial(args.initial)
    out = check_output_dir(args.out) if args.out else None

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.robustness.episodes import episode_problem, make_episodes, randomised, start_problem

    problem = episode_problem(terrain=args.terrain, robot=args.robot)
    if problem is not None:
        raise ConfigError(f"--{problem}")
    if args.robot is not None or args.friction is not None:  # a sampled profile with friction: one line here
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.robot import load_robot

        profile = load_robot(args.robot) if args.robot is not None else None
        friction_of(args, profile)
        check_sampled_world(profile, model_error=args.model_error > 0)
    episodes = make_episodes(gains=gains, initial=initial.name, episodes=args.episodes, max_steps=args.max_steps,
                             seed=args.seed, actuation=args.actuation, terrain=args.terrain, robot=args.robot,
                             model_sigma=args.model_error, start=args.start, friction=args.friction)
    if getattr(args, "walker", None) is None:  # the simulator's walking start, once here (a walker of its own starts itself)
        problem = start_problem(episodes[0])
        if problem is not None:
            robot = f" under robot {args.robot}" if args.robot else ""
            raise SimulationError(f"{label}{robot}: {problem}; --start rest measures the episodes from rest")
    varied = randomised(terrain=args.terrain, robot=args.robot, model_sigma=args.model_error)
    if not varied:
        print("walktune: warning: nothing is randomised (no rough terrain, sensor noise or model error): every"
              " episode is the same walk, and the interval treats copies of one as independent", file=sys.stderr)
    settings = {"gains": label, "randomised": varied, "initial": initial.name, "actuation": args.actuation,
                "terrain": args.terrain, "robot": args.robot, "model_error": args.model_error, "seed": args.seed,
                "max_steps": args.max_steps, "workers": args.workers, "start": args.start}
    if args.friction is not None:
        settings["friction"] = args.friction
    # loaded before the run: an interrupted run reports at once (scipy.stats takes seconds on a loaded machine)
    import scipy.stats  # noqa: F401

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.robustness.report import format_summary, summarize, survival_plot

    t0 = time.perf_counter()
    results, interrupted = _run(episodes, args)

    report = summarize(results, requested=args.episodes, settings=settings, wall_time=time.perf_counter() - t0)
    text = json.dumps(jsonable(report), allow_nan=False)
    if out is not None:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.config import write_text_atomic

        write_text_atomic(out / "robustness.json", text + "\n")
        if report["episodes_done"]:
            survival_plot(report, out / "survival.png")
    print(text if args.json else format_summary(report))
    sys.stdout.flush()
    if interrupted:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune import interrupt

        print("walktune: interrupted", file=sys.stderr)
        return interrupt.exit_status()
    if report["errors"]:
        print(f"walktune: error: {len(report['errors'])} episodes raised (not counted as falls):"
              f" {next(iter(report['errors'].values()))}", file=sys.stderr)
        return 1
    return 0


def _run(episodes, args) -> tuple[list, bool]:
    """The finished episodes, and whether a signal stopped the run."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.progress import progress_bar
    from walktune.robustness.episodes import run_episodes

    results: list = []
    steps = falls = 0
    bar = progress_bar(total=len(episodes), desc="robustness", unit="episode", enabled=not args.no_progress)
    try:
        for r in run_episodes(episodes, workers=args.workers, walker=getattr(args, "walker", None)):
            results.append(r)
            steps += r.steps
            falls += r.fell
            bar.set_postfix_str(f"{steps} steps, {falls} falls", refresh=False)
            bar.update()
    except KeyboardInterrupt:  # SIGINT / SIGTERM (walktune.interrupt): report what was measured
        return results, True
    finally:
        bar.close()
    return results, False
