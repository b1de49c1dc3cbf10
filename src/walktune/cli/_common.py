"""Helpers shared by the subcommands: the run arguments of simulate and
animate (gains, initial state, duration, ...), the gait arguments of push,
uncertainty and sweep, and light input loading. The argument types
(`walktune.cli._argtypes`) and the output of metrics with units
(`walktune.cli._output`) are re-exported here.

Nothing here imports numpy, casadi or the simulator at module level: these
helpers run before any heavy work, so bad input fails fast with one line.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from walktune.cli._argtypes import (
    FRAME_SIDE,
    MAX_SEED,
    DeprecatedAlias,
    duration_s,
    enum_choices,
    finite_float,
    frame_size,
    nonnegative_float,
    positive_float,
    positive_int,
    push_spec,
    seed_int,
    step_s,
    worker_count,
)
from walktune.cli._output import check_output_dir, format_metrics, jsonable, metrics_json
from walktune.errors import ConfigError
from walktune.plant.variant import Actuation

if TYPE_CHECKING:
    from walktune.config import InitialStateSpec

__all__ = [
    "FRAME_SIDE",
    "enum_choices",
    "add_actuation_argument",
    "add_robot_argument",
    "load_robot_arg",
    "terrain_spec",
    "terrain_of",
    "EXPERIMENT_GAINS",
    "positive_int",
    "seed_int",
    "worker_count",
    "MAX_SEED",
    "finite_float",
    "positive_float",
    "duration_s",
    "step_s",
    "nonnegative_float",
    "push_spec",
    "frame_size",
    "add_run_arguments",
    "add_gait_arguments",
    "add_friction_argument",
    "friction_of",
    "load_gait",
    "modes_of",
    "ACTUATION_CHOICES",
    "DeprecatedAlias",
    "RunInputs",
    "load_run_inputs",
    "resolve_initial",
    "check_output_dir",
    "jsonable",
    "metrics_json",
    "format_metrics",
    "MAX_SLOPE_DEG",
]

#: Steepest ground slope accepted on the command line, degrees.
MAX_SLOPE_DEG = 45.0


# ---- the arguments of a rollout ---------------------------------------------------


#: The default of --gains: for one rollout (simulate, animate), the speed library's v0.81, which walks in the
#: default joints mode; for the paper's experiments (push, uncertainty, sweep), the paper's Table II.
_GAINS_DEFAULTS = {"run": "v0.81, the library's 0.81 m/s gait, which walks in joints",
                   "gait": "table2, the paper's Table II, as in its experiments"}
EXPERIMENT_GAINS = "table2"


def _add_gains_and_initial(parser: argparse.ArgumentParser, default: str) -> None:
    """--gains and --initial (the gait and its start), for both argument sets below; default: a key of
    _GAINS_DEFAULTS."""
    parser.add_argument("--gains", metavar="YAML", default=None,
                        help="gain file, or the name of a packaged set: table2 (the paper's Table II; walks in"
                             " ideal), table3, tuned_efficient, v0.60 ... v1.20 (the speed library), robot_v0.81"
                             " (0.81 m/s under --robot human_scale) (default:"
                             f" {_GAINS_DEFAULTS[default]})")
    parser.add_argument("--initial", metavar="NAME|YAML", default="fig4",
                        help="initial state: a name from configs/initial_states.yaml (fig4, fig5, fig6)"
                             " or a YAML file with q: (default: fig4)")


def add_actuation_argument(parser: argparse.ArgumentParser, *, both: bool = False, help: str | None = None) -> None:
    """--actuation, parsed to an `Actuation` (both=True: also 'both', kept as text; `modes_of`)."""
    parser.add_argument("--actuation", **enum_choices(Actuation, *(("both",) if both else ())),
                        default=Actuation.JOINTS,
                        help=help or "joints: torques u of eq. (15) drive the joints (the paper); ideal: Q_d drives"
                                     " the model directly (default: joints)")


def add_run_arguments(parser: argparse.ArgumentParser, duration: float = 10.0) -> None:
    """Add --gains, --initial, --duration, --actuation, --slope, --dt, --push, --biped."""
    _add_gains_and_initial(parser, "run")
    parser.add_argument("--duration", type=duration_s, default=duration, metavar="S",
                        help=f"simulated time, s (default: {duration:g})")
    add_actuation_argument(parser)
    add_terrain_arguments(parser)
    add_friction_argument(parser)
    parser.add_argument("--dt", type=step_s, default=None, metavar="S",
                        help="integration step, s (default: the simulator's)")
    parser.add_argument("--push", type=push_spec, action="append", default=[], metavar="T:DUR:FX[:FY]",
                        help="a push on the torso CoM starting at T s for DUR s with force FX (and FY) N;"
                             " repeatable, e.g. --push 5.1:0.2:200")
    parser.add_argument("--biped", metavar="YAML", default=None,
                        help="biped parameter file (default: the paper's Table I biped)")
    add_robot_argument(parser)
    parser.add_argument("--seed", type=seed_int, default=None, metavar="N",
                        help="seed of a --robot profile's sensor noise (default 0; the same seed repeats a run bit"
                             " for bit)")


def add_robot_argument(parser: argparse.ArgumentParser) -> None:
    """--robot NAME|FILE: the robot profile a gait is judged with (walktune.robot)."""
    parser.add_argument("--robot", metavar="NAME|FILE", default=None,
                        help="robot profile: a packaged name (paper, human_scale) or a YAML file: torque limits,"
                             " torque-speed limits, rotor inertia, joint friction and motor losses of the joints"
                             " (joints only; default: paper, the paper's world)")


def load_robot_arg(args: argparse.Namespace, actuations=("joints",)):
    """The --robot profile (None when not given or the paper's world), checked for every actuation it will
    run under: a one-line ConfigError where it cannot apply."""
    value = getattr(args, "robot", None)
    if value is None:
        return None
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.robot import load_robot

    robot = load_robot(value)
    for actuation in actuations:
        robot.check_actuation(actuation, where=f"--robot {value}")
    return None if robot.is_paper else robot  # the paper's world: exactly as without --robot


def terrain_spec(text: str):
    """--terrain SPEC -> `walktune.ground.Terrain` (argparse type: a bad spec is one line, exit 2)."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.ground import parse_terrain

    try:
        return parse_terrain(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def friction_coefficient(text: str) -> float:
    """--friction MU -> float > 0, inf allowed (argparse type: anything else is one line, exit 2)."""
    try:
        mu = float(text)
    except ValueError:
        mu = math.nan
    if not mu > 0:  # NaN fails too
        raise argparse.ArgumentTypeError(f"friction = {text}: expected a Coulomb friction coefficient > 0 (inf: the"
                                         " feet never slip)")
    return mu


def add_friction_argument(parser: argparse.ArgumentParser) -> None:
    """--friction MU: the feet's Coulomb coefficient (not given: None, the --robot profile's friction_mu, inf
    without one: no slip; `friction_of`)."""
    parser.add_argument("--friction", type=friction_coefficient, default=None, metavar="MU",
                        help="Coulomb friction coefficient of the feet on the ground: a foot whose force would"
                             " leave the cone |F_t| <= MU F_n slips (default: the --robot profile's friction_mu,"
                             " else inf, the feet never slip; inf: no slip whatever the profile); see"
                             " docs/ground.md")


def friction_of(args: argparse.Namespace, robot: Any = None) -> float:
    """The friction coefficient a run uses: --friction when given, else the robot profile's friction_mu (a
    `RobotProfile` or None), else inf (no slip). A one-line ConfigError where it cannot apply: a finite mu
    with the profile's sampled controller (not simulated yet)."""
    mu = getattr(args, "friction", None)
    if mu is None:
        mu = robot.friction_mu if robot is not None else math.inf
    if robot is not None and robot.sampled and math.isfinite(mu):
        raise ConfigError(f"--robot {robot.name} --friction {mu:g}: a sampled controller with Coulomb friction is"
                          " not simulated yet (give --friction inf, or a profile without sampling)")
    return mu


def exit_on_raised(runs: Any) -> int:
    """The exit status of a command's runs, (label, RolloutSummary) pairs: 1 and one stderr line naming the
    first that raised (status 'error': not physics, never a fall or a verdict), after what was measured; else 0."""
    raised = [(label, s) for label, s in runs if s.status == "error"]
    if not raised:
        return 0
    label, first = raised[0]
    print(f"walktune: error: {len(raised)} runs raised (errors, not falls): {label}: {first.reason}", file=sys.stderr)
    return 1


def check_sampled_world(robot: Any, *, terrain: Any = None, model_error: bool = False) -> None:
    """A one-line ConfigError where the profile's sampled controller (or noisy sensors) cannot run, before any
    rollout (`walktune.sim.rollout` refuses it there): a profiled --terrain (a `Terrain`), a model error."""
    if robot is None:
        return
    if terrain is not None and (problem := robot.sampled_problem(terrain=terrain.spec)):
        raise ConfigError(f"--robot {robot.name} --terrain {terrain.spec}: {problem}")
    if model_error and (problem := robot.sampled_problem(model_error=True)):
        raise ConfigError(f"--robot {robot.name}: {problem}")


def add_terrain_arguments(parser: argparse.ArgumentParser) -> None:
    """--slope DEG and --terrain SPEC (the ground; --slope DEG is short for --terrain slope:DEG)."""
    parser.add_argument("--slope", type=finite_float, default=0.0, metavar="DEG",
                        help="ground slope, degrees, positive uphill (default: 0); short for --terrain slope:DEG")
    parser.add_argument("--terrain", type=terrain_spec, default=None, metavar="SPEC",
                        help="the ground: flat, slope:DEG, steps:H1@X1,H2@X2,... (m), rough:sigma=S,corr=L,seed=N"
                             " (S, L in m; a seeded random profile), ramp:DEG (a slope as a height profile); see"
                             " docs/ground.md (default: flat)")


def terrain_of(args: argparse.Namespace):
    """The `Terrain` of --slope / --terrain (None: flat); a ConfigError when both are given."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.ground import Terrain

    terrain = getattr(args, "terrain", None)
    slope = getattr(args, "slope", 0.0)
    if abs(slope) >= MAX_SLOPE_DEG:
        raise ConfigError(f"--slope {slope:g}: expected a slope between -{MAX_SLOPE_DEG:g} and"
                          f" {MAX_SLOPE_DEG:g} degrees")
    if terrain is not None and slope:
        raise ConfigError(f"--slope {slope:g} with --terrain {terrain.spec}: give one of them (--slope DEG is"
                          " --terrain slope:DEG)")
    if terrain is None and slope:
        return Terrain(kind="slope", slope_deg=slope)
    return terrain


#: --actuation of the experiments (push, uncertainty, sweep): one mode or both.
ACTUATION_CHOICES = (*(a.value for a in Actuation), "both")


def add_gait_arguments(parser: argparse.ArgumentParser, sim_duration: float) -> None:
    """--gains, --initial, --actuation, --sim-duration, --robot, --friction (the gait of an experiment)."""
    _add_gains_and_initial(parser, "gait")
    add_actuation_argument(parser, both=True, help="joints: eq. (15) torques drive the joints; ideal: Q_d drives"
                                                   " the model; both (default: joints)")
    parser.add_argument("--sim-duration", type=duration_s, default=sim_duration, metavar="S",
                        help=f"simulated time of each run, s (default: {sim_duration:g})")
    add_robot_argument(parser)
    add_friction_argument(parser)


def load_gait(args: argparse.Namespace):
    """A GaitSpec of the command-line gait (gains file, initial state); one-line ConfigError for bad input."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import resolve_gains_path
    from walktune.controller.gains import Gains
    from walktune.experiments.gaits import GaitSpec

    gains_path = resolve_gains_path(args.gains if args.gains is not None else EXPERIMENT_GAINS)
    gains = Gains.from_yaml(gains_path)
    initial, _ = resolve_initial(args.initial)
    robot = load_robot_arg(args, modes_of(args)) if hasattr(args, "actuation") else load_robot_arg(args)
    check_sampled_world(robot, terrain=getattr(args, "terrain", None))
    label = f"{gains_path.name} from {initial.name}" + (f" on {robot.name}" if robot is not None else "")
    friction = getattr(args, "friction", None)
    if math.isfinite(friction_of(args, robot)) and friction is not None:
        label += f" at mu {friction:g}"
    return GaitSpec(key="custom", figure="", gains=gains_path.stem, initial=initial.name,
                    label=label, gain_set=gains, initial_state=initial, robot=robot, friction=friction)


def modes_of(args: argparse.Namespace) -> tuple[Actuation, ...]:
    """--actuation as the modes to run."""
    return (Actuation.IDEAL, Actuation.JOINTS) if args.actuation == "both" else (Actuation(args.actuation),)


@dataclass(frozen=True)
class RunInputs:
    """Validated inputs of one rollout (loaded without the simulator).

    gains: walktune.Gains; gains_path: its file; initial: the initial state
    (q, qdot, contact); from_file: True when --initial was a YAML file;
    duration, dt (or None): s; slope: rad; actuation: an `Actuation`;
    pushes: (t_start s, duration s, fx N, fy N) tuples; biped_path: YAML or None;
    terrain: `walktune.ground.Terrain` or None (flat; a slope is slope:DEG, and `slope` its angle).
    robot: the `walktune.robot.RobotProfile` of --robot, or None (the paper's world).
    friction: the feet's Coulomb coefficient of --friction (None: not given, the
    robot profile's friction_mu, else inf: no slip).
    """

    gains: Any
    gains_path: Path
    initial: InitialStateSpec
    from_file: bool
    duration: float
    dt: float | None
    slope: float
    actuation: Actuation
    pushes: tuple[tuple[float, float, float, float], ...]
    biped_path: Path | None
    terrain: Any = None
    robot: Any = None
    seed: int | None = None
    friction: float | None = None


def resolve_initial(arg: str) -> tuple[InitialStateSpec, bool]:
    """--initial NAME|YAML -> (spec, from_file). Unknown names list the known ones."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import did_you_mean, load_initial_state_file, load_initial_states

    if arg.endswith((".yaml", ".yml")) or os.sep in arg or Path(arg).is_file():
        return load_initial_state_file(arg), True
    known = load_initial_states()
    if arg not in known:
        raise ConfigError(
            f"--initial {arg!r}: unknown initial state; known: {', '.join(known)}"
            " (or give a YAML file with q:)" + did_you_mean(arg, known)
        )
    return known[arg], False


def load_run_inputs(args: argparse.Namespace) -> RunInputs:
    """Check the run arguments and load the light inputs (gains, initial state,
    the biped file's syntax). Raises a one-line ConfigError."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import load_yaml, resolve_gains_path
    from walktune.controller.gains import Gains

    terrain = terrain_of(args)
    if args.dt is not None and args.dt >= args.duration:
        raise ConfigError(f"--dt {args.dt:g}: the step must be smaller than --duration {args.duration:g}")
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.sim.run_length import run_length_problem

    problem = run_length_problem(args.duration, args.dt)
    if problem is not None:  # e.g. 1e6 steps: refused before the trajectory's buffers are allocated
        raise ConfigError(f"--duration {args.duration:g}" + (f" --dt {args.dt:g}" if args.dt else "") + f": {problem}")
    for push in args.push:
        if push[0] >= args.duration:
            raise ConfigError(f"--push {push[0]:g}:{push[1]:g}:{push[2]:g}: starts at or after the end of the"
                              f" run (--duration {args.duration:g})")
    gains_path = resolve_gains_path(args.gains)
    gains = Gains.from_yaml(gains_path)
    initial, from_file = resolve_initial(args.initial)
    biped_path = Path(args.biped) if args.biped else None
    if biped_path is not None:
        load_yaml(biped_path)  # missing or malformed file: fail before the heavy work
    return RunInputs(
        gains=gains,
        gains_path=gains_path,
        initial=initial,
        from_file=from_file,
        duration=args.duration,
        dt=args.dt,
        slope=terrain.line_angle if terrain is not None else 0.0,
        actuation=args.actuation,
        pushes=tuple(args.push),
        biped_path=biped_path,
        terrain=terrain,
        robot=load_robot_arg(args, (args.actuation,)),
        seed=getattr(args, "seed", None),
        friction=getattr(args, "friction", None),
    )


