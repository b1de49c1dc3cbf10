"""The study file (studies/*.yaml): what is tuned, on what, towards what.

Every field's kind, unit, bounds and default are declared once, in
`walktune.tuning.study_schema` (the tables of docs/file-formats.md); the
scenarios are read by `walktune.tuning.study_scenarios`, the objectives and
constraints by `walktune.tuning.study_goals`. `load_study_spec` reads a
file, `study_spec_from_mapping` the same layout held as a mapping.

Layout (every key is checked; unknown keys are errors)::

    name: quickstart                  # the study's name in its storage
    description: ...                  # optional
    base_gains: table2                # a packaged set by name, or a gain file
                                      # (relative to THIS file's folder)
    actuation: joints                 # joints (default) | ideal
    robot: human_scale                # optional robot profile (walktune.robot): a packaged
                                      # name or a file relative to THIS file's folder
    seed: 1                           # default 0
    n_trials: 48                      # total finished trials wanted
    sampler: tpe                      # tpe | nsga2 | cmaes | random | pycma,
                                      # or {name: tpe, OPTION: VALUE, ...}
                                      # (options, types, bounds:
                                      # walktune.tuning.sampler_options)
    storage: null                     # optional; default results/studies.log
    space:                            # see walktune.tuning.space
      k_d2@1: {low: 500, high: 900}
    scenarios:                        # every trial is scored on all of them
      - {initial: fig4, duration: 7}
      - initial: fig4
        duration: 10
        slope: 0                      # deg
        terrain: flat                 # or slope:DEG, steps:H@X,..., rough:sigma=S,corr=L,seed=N (docs/ground.md)
        pushes: [{at: 4.0, duration: 0.2, force: 200}]   # s, s, N (+ forward)
    objectives:                       # one (single) or several (Pareto front)
      - minimize: cot
    constraints:                      # optional; feasible when all hold
      target_speed: {value: 0.81, tol: 0.05}   # m/s
      survival_time: {min: 1.0}
    stability_method: fd              # fd (default) | exact | exact_quick: the Jacobian
                                      # behind the stability scores (not with a robot)

Objective and constraint metrics are the aggregate scores of
`walktune.tuning.evaluate.Evaluation` (survived, survival_time, cot, speed,
speed_error, stride_spread, double_support, and the stability scores
floquet_max, gsn, push_margin, basin of `walktune.stability`, and the
actuators' margin peak_torque (N m, the largest |u| over the scenarios that
walked) and saturated (0-1, the largest per-joint saturated fraction of the
time, averaged over the scenarios; 0 without torque limits, 1 for a
scenario that did not walk), all computed only
when a study names them, e.g. ``constraints: {saturated: {max: 0.0}}``,
``constraints: {floquet_max: {max: 0.8}}`` or
``objectives: [{minimize: cot}, {maximize: push_margin}]``; the stability
scores on the first
scenario without pushes, its slope and friction: its terrain must repeat
from stride to stride (flat or slope:DEG; another is a one-line error, as
with `walktune stability --terrain`), and with stability_method exact or
exact_quick it may not name a friction; under exact_quick floquet_max alone is
scored from an exact DP kept within 1e-3 of z*,
`walktune.stability.sensitivity.score_point`); `survival` is accepted for survival_time). ``stability``, the former name of
stride_spread, still loads with a deprecation message, and a stored study
written with it still resumes (its identity keeps the name as written). Constraint values follow Optuna's convention, feasible when
<= 0: ``target_speed``: speed_error - tol, with speed_error the mean over
the scenarios of |v_i - value| (a scenario that did not walk counts as
0 m/s); ``METRIC: {min: a}``: a - METRIC; ``METRIC: {max: b}``: METRIC - b.

A scenario may be a randomised family (``family: {episodes: 8, max_steps:
100, seed: 0, terrain: ..., robot: ..., model_error: 0.1, push: {force: 150,
window: [2, 8]}, early_stop: true}``, `walktune.tuning.family`): the same
draws for every trial, scored by fall_rate (falls per step) and
steps_walked (mean steps per episode), which a study names as objectives or
constraints (``fall_rate: {max: 0.001}``, ``steps_walked: {min: 90}``;
early_stop looks at those bounds).

The model_error constraint also takes the options of its screen
(`walktune.tuning.model_error_score`): ``model_error: {min: 0.96, draws: 50,
seed: 1, duration: 10, sigma: 0.1, early_stop: true}`` (each optional;
draws >= 1, seed >= 0, duration > 0 s, sigma >= 0; early_stop needs min:
the draws stop once min cannot be reached); the draws walk that scenario's
terrain with its friction. Given options are part of the
study's identity; a study without them keeps its former identity.
"""
from __future__ import annotations

import dataclasses
import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from walktune.config import Fields, load_initial_states, load_yaml, resolve_gains_path
from walktune.config.schema import Kind
from walktune.controller.gains import Gains
from walktune.errors import ConfigError
from walktune.plant.variant import Actuation
from walktune.robot import load_robot
from walktune.tuning.evaluate import RETURN_MAP_SCORES, Scenario, on_demand, stability_scenario
from walktune.tuning.sampler_options import SAMPLER_OPTIONS, check_sampler_options
from walktune.tuning.samplers import make_sampler
from walktune.tuning.space import SearchSpace, load_space
from walktune.tuning.study_goals import (
    Constraint,
    Objective,
    family_bounds,
    read_constraints,
    read_objectives,
    screen_kwargs,
)
from walktune.tuning.study_scenarios import read_scenarios
from walktune.tuning.study_schema import SAMPLERS, STUDY

__all__ = [
    "QUICK_RULE",
    "SAMPLERS",
    "STUDY_KEYS",
    "Constraint",
    "Objective",
    "StudySpec",
    "family_bounds",
    "load_study_spec",
    "robot_reference",
    "screen_kwargs",
    "study_spec_from_mapping",
]

#: The identity's `stability_rule` of an exact_quick study: the rule of its floquet_max score
#: (`walktune.stability.sensitivity.score_point`: a symmetric trial's from the step map first; the stride's kept
#: without its confirming rollout under a stated curvature bound), so that a journal scored by a former rule (the
#: stride's alone: no `stability_rule`; "step map first": the stride's with its confirming rollout) is refused on
#: resume.
QUICK_RULE = "step map first; stride by a curvature bound"
#: Samplers that handle a single objective only.
SINGLE_OBJECTIVE_SAMPLERS = ("cmaes", "pycma")
#: Options of the pycma sampler: sigma0 (initial step in the unit box), popsize.
PYCMA_OPTIONS = tuple(SAMPLER_OPTIONS["pycma"])
#: The top-level keys of a study file (an optimize --space file may be one).
STUDY_KEYS = STUDY.keys
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


@dataclass(frozen=True)
class StudySpec:
    """A validated study file (module docstring).

    source: the file as given; base_gains_path: the base gain file, resolved
    against the study file's folder; base_gains: the loaded `walktune.Gains`;
    target_speed: m/s or None; sampler_options: keyword options of the
    sampler; storage: URL or .log path, or None for the default.
    """

    name: str
    source: str
    base_gains_path: str
    base_gains: Any = field(repr=False)
    space: SearchSpace
    scenarios: tuple[Scenario, ...]
    objectives: tuple[Objective, ...]
    constraints: tuple[Constraint, ...] = ()
    target_speed: float | None = None
    sampler: str = "tpe"
    sampler_options: Mapping[str, Any] = field(default_factory=dict)
    n_trials: int = 50
    seed: int = 0
    storage: str | None = None
    actuation: Actuation = Actuation.JOINTS
    description: str = ""
    robot: Any = None
    #: the fixed point's Jacobian behind the stability scores: 'fd' or 'exact' (`walktune.stability.scores`)
    stability_method: str = "fd"

    @property
    def directions(self) -> list[Literal["minimize", "maximize"]]:
        """The objectives' directions, in Optuna's words."""
        return ["maximize" if o.direction == "maximize" else "minimize" for o in self.objectives]

    @property
    def multi_objective(self) -> bool:
        return len(self.objectives) > 1

    @property
    def on_demand_scores(self) -> tuple[str, ...]:
        """The scores computed only when asked (`walktune.tuning.evaluation.ON_DEMAND_SCORES`: the
        stability, family and margin ones) that the objectives and constraints name (what
        `evaluate(scores=...)` must compute)."""
        return on_demand({o.metric for o in self.objectives} | {c.metric for c in self.constraints})

    @property
    def stability_scores(self) -> tuple[str, ...]:
        """Deprecated name of `on_demand_scores` (it holds more than the stability scores)."""
        return self.on_demand_scores

    @property
    def family_options(self) -> dict[str, Any]:
        """Keyword options of `family_scores` (the early stop's bounds): `family_bounds`."""
        return family_bounds(self.identity()["constraints"])

    @property
    def model_error_options(self) -> dict[str, Any]:
        """Keyword options of `model_error_score` from the model_error
        constraint's screen options (`screen_kwargs`); {} when none."""
        return screen_kwargs(self.identity()["constraints"])

    def identity(self) -> dict[str, Any]:
        """What a study in a storage is bound to (plain data): resuming it from a
        spec whose identity differs is refused. n_trials and storage are not
        part of it (a study can be continued to more trials, or copied).
        base_gains is the base gain table in the gain-file layout, so that
        `Gains.from_dict` rebuilds it exactly."""
        base = {k: v for k, v in self.base_gains.to_dict().items() if k not in ("name", "description")}
        identity = {
            "space": self.space.to_dict(),
            "scenarios": [s.to_dict() for s in self.scenarios],
            "objectives": [{o.direction: o.written or o.metric} for o in self.objectives],
            "constraints": [
                {"name": c.name, "metric": c.written or c.metric, "kind": c.kind, "bound": c.bound,
                 **({"options": dict(c.options)} if c.options else {})}
                for c in self.constraints
            ],
            "target_speed": self.target_speed,
            "actuation": self.actuation,
            "sampler": self.sampler,
            "sampler_options": dict(self.sampler_options),
            "seed": self.seed,
            "base_gains": base,
        }
        if self.robot is not None:  # only then: the identity of studies without one is unchanged
            identity["robot"] = self.robot.to_dict()
        if self.stability_method != "fd":  # likewise: the studies scored by central differences keep theirs
            identity["stability_method"] = self.stability_method
        if self.stability_method == "exact_quick":  # its rule since a symmetric trial's score takes the step map
            identity["stability_rule"] = QUICK_RULE  # first: a journal of the former rule does not resume
        return json.loads(json.dumps(identity))  # as stored: string keys, lists


def _sampler(top: Fields, n_objectives: int) -> tuple[str, dict[str, Any]]:
    """(sampler name, its options) of `sampler: NAME` or `sampler: {name: NAME, OPTION: VALUE}`."""
    if isinstance(top.raw("sampler", "tpe"), Mapping):
        sf = top.mapping("sampler")
        name = sf.string("name", choices=SAMPLERS)
        options = {k: v for k, v in sf.data.items() if k != "name"}
    else:
        name, options = STUDY.get(top, "sampler", kind=Kind.TEXT, choices=SAMPLERS), {}
    if name in SINGLE_OBJECTIVE_SAMPLERS and n_objectives > 1:
        raise ConfigError(
            f"{top.source}: sampler = {name!r}: handles one objective only, the study has {n_objectives};"
            " use nsga2, tpe or random for a Pareto front"
        )
    # each option declared with its type and bounds (`walktune.tuning.sampler_options`)
    return name, check_sampler_options(name, options, source=top.source)


def _robot(top: Fields, folder: Path, actuation: str, scenarios: tuple[Scenario, ...]) -> Any:
    """The study's `robot:` profile (a packaged name or a YAML file relative to `folder`, the study's), checked
    for every actuation its scenarios run under; None when absent or the paper's world."""
    raw = STUDY.get(top, "robot")
    if raw is None:
        return None
    found = _robot_file(raw, folder, top.source)
    try:
        robot = load_robot(found)
        for mode in {actuation} | {s.actuation for s in scenarios if s.actuation}:
            robot.check_actuation(mode, where=f"robot = {raw!r}")
    except ConfigError as exc:
        raise ConfigError(f"{top.source}: {exc}") from None
    for i, s in enumerate(scenarios):  # a sampled controller with Coulomb friction is not simulated yet
        mu = robot.friction_mu if s.friction is None else s.friction
        if robot.sampled and math.isfinite(mu):
            raise ConfigError(f"{top.source}: scenarios.{i}.friction = {mu:g}: robot = {raw!r} has a sampled"
                              " controller, which is not simulated with Coulomb friction yet")
        # a sampled controller on a profiled ground: the scenario's own terrain, and a family's that walks
        # under the study's robot (a family with a robot of its own is checked where it is read)
        grounds = [(f"scenarios.{i}.terrain", s.terrain)]
        if s.family is not None and s.family.robot is None:
            grounds.append((f"scenarios.{i}.family.terrain", s.family.terrain))
        for where, spec in grounds:
            if (problem := robot.sampled_problem(terrain=spec)) is not None:
                raise ConfigError(f"{top.source}: {where} = {spec!r}: robot = {raw!r}: {problem}")
    return None if robot.is_paper else robot


def _robot_file(raw: str, folder: Path, source: str) -> Path | str:
    """A `robot:` value of the file `source`: a .yaml / .yml name is the profile file relative to
    `folder` (the file's; one ConfigError line naming the field when it is not there), else a packaged
    name."""
    if not raw.endswith((".yaml", ".yml")):
        return raw
    path = folder / raw
    if not path.is_file():
        raise ConfigError(f"{source}: robot = {raw!r}: file not found (looked for {os.fspath(path)}; relative"
                          " paths are read from the file's folder)")
    return path


def robot_reference(raw: str, *, folder: Path, source: str) -> str:
    """A `robot:` value of the file `source` (a study's, or a library's: `walktune.library.spec`) as
    episodes and generated study files elsewhere load it: the packaged name, or the profile file's
    absolute path (read relative to `folder`, the file's folder, as `_robot` reads it)."""
    found = _robot_file(raw, folder, source)
    return os.fspath(found.resolve()) if isinstance(found, Path) else found


def _family_on(family: Any, ref: str) -> Any:
    """A scenario's family on the study's robot profile `ref` where it names none of its own (a family that
    names one keeps it)."""
    if family is None or family.robot is not None:
        return family
    return dataclasses.replace(family, robot=ref)


def _stability_method(top: Fields, robot: Any) -> str:
    """The study's `stability_method:` (fd, exact or exact_quick); the exact ones are refused where its tangents do not model the
    plant (a robot profile's actuators: the rule of `walktune stability --method exact`)."""
    method: str = STUDY.get(top, "stability_method")
    if method != "fd" and robot is not None:
        raise top.error("stability_method", f"the exact tangents model the paper's actuators only, and the study"
                                            f" runs on robot {robot.name!r}; use fd", method)
    return method


def _stability_ground(top: Fields, scenarios: tuple[Scenario, ...], named: set[str], method: str) -> None:
    """The scenario the return-map scores are computed on (`walktune.tuning.evaluate.stability_scenario`)
    walks where they can be: a ground that repeats from stride to stride (flat, slope:DEG: the rule of
    `walktune stability --terrain`), and no friction under the exact method (`--method exact --friction`);
    else one ConfigError line naming its field. (They run on its slope and friction; model_error's draws on
    its terrain and friction.)"""
    wanted = [n for n in RETURN_MAP_SCORES if n in named]
    if not wanted:
        return
    i = stability_scenario(scenarios)
    sc = scenarios[i]
    ground = sc.ground()
    if ground is not None and ground.kind not in ("flat", "slope"):
        raise top.error(f"scenarios.{i}.terrain", f"{', '.join(wanted)} need a ground that repeats from stride to"
                                                  " stride (flat or slope:DEG): a gait has no fixed point on it"
                                                  " (the stability scores use the first scenario without pushes)",
                        sc.terrain)
    if method != "fd" and sc.friction is not None and math.isfinite(sc.friction):
        raise top.error(f"scenarios.{i}.friction", f"stability_method {method}: the exact Jacobian's saltation matrices"
                                                   " do not cover the stick/slip events; use fd", sc.friction)


def load_study_spec(path: str | os.PathLike) -> StudySpec:
    """Read and validate a study file (module docstring).

    Raises a one-line ConfigError naming the file and the field for any bad
    key, value, gain name, bound, sampler or missing file.
    """
    return study_spec_from_mapping(load_yaml(path), source=os.fspath(path))


def study_spec_from_mapping(data: Mapping[str, Any], *, source: str,
                            folder: str | os.PathLike | None = None) -> StudySpec:
    """Validate a study held as a mapping in the study file's layout (module
    docstring), as `load_study_spec` does a file's: errors name `source`;
    relative base_gains and robot files are read from `folder` (default:
    the folder of `source`)."""
    top = Fields(data, source)
    here = Path(source).parent if folder is None else Path(folder)
    STUDY.check(top)
    name = STUDY.get(top, "name")
    if not _NAME_RE.match(name):
        raise top.error("name", "use letters, digits, '_', '-' and '.' only", name)
    actuation = Actuation(STUDY.get(top, "actuation"))

    base_raw = STUDY.get(top, "base_gains")
    try:  # a file (relative to the study file's folder) or a packaged set by name (table2)
        base_path = resolve_gains_path(base_raw, option="base_gains", folder=here)
    except ConfigError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    if not base_path.is_file():
        raise top.error("base_gains", f"file not found (looked for {os.fspath(base_path)}; relative paths"
                                      " are read from the study file's folder)", base_raw)
    base = Gains.from_yaml(base_path)

    space = load_space(STUDY.get(top, "space"), base)
    base.with_values(space.from_unit([0.5] * space.dimension), source=f"{source}: space")
    scenarios = read_scenarios(top, list(load_initial_states()))
    robot = _robot(top, here, actuation, scenarios)
    if robot is not None:
        ref = robot_reference(STUDY.get(top, "robot"), folder=here, source=top.source)
        scenarios = tuple(dataclasses.replace(s, robot=robot, family=_family_on(s.family, ref)) for s in scenarios)
    objectives = read_objectives(top)
    constraints, target = read_constraints(top)
    if any(o.metric == "speed_error" for o in objectives) and target is None:
        raise top.error("objectives", "speed_error needs constraints.target_speed: {value: V, tol: T}")
    sampler, options = _sampler(top, len(objectives))
    spec = StudySpec(
        name=name,
        source=source,
        base_gains_path=os.fspath(base_path),
        base_gains=base,
        space=space,
        scenarios=scenarios,
        objectives=objectives,
        constraints=constraints,
        target_speed=target,
        sampler=sampler,
        sampler_options=options,
        n_trials=STUDY.get(top, "n_trials"),
        seed=STUDY.get(top, "seed"),
        storage=STUDY.get(top, "storage"),
        actuation=actuation,
        description=STUDY.get(top, "description"),
        robot=robot,
        stability_method=_stability_method(top, robot),
    )
    named = {o.metric for o in objectives} | {c.metric for c in constraints}
    _stability_ground(top, scenarios, named, spec.stability_method)
    family_named = named & {"fall_rate", "steps_walked"}
    if family_named and not any(s.family is not None for s in scenarios):
        raise top.error("scenarios", f"{', '.join(sorted(family_named))} needs a scenario with a family:"
                                     " (episodes on randomised draws, walktune.tuning.family)")
    # the model-error draws of a screen or a family: not with a sampled controller
    if robot is not None and (problem := robot.sampled_problem(model_error=True)) is not None:
        if "model_error" in named:
            raise top.error("robot", f"the model_error screen: {problem}", STUDY.get(top, "robot"))
        for i, s in enumerate(scenarios):
            if s.family is not None and s.family.model_error > 0:
                raise top.error(f"scenarios.{i}.family.model_error", f"robot = {STUDY.get(top, 'robot')!r}: "
                                + problem, s.family.model_error)
    if sampler != "pycma":
        try:
            make_sampler(spec, spec.seed)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{source}: sampler: {' '.join(str(exc).split())}") from None
    return spec
