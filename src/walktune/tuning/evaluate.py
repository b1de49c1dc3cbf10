"""Scoring a gain set on a list of scenarios. Pure: knows nothing of Optuna.

`evaluate(gains, scenarios)` runs one rollout per `Scenario`
(`walktune.tuning.scenario`) and condenses the rollouts into an
`Evaluation` (`walktune.tuning.evaluation`: per-scenario metrics and a few
aggregate scores that a sampler can use directly, each a finite float, a
fall or an unmeasurable quantity scored with a documented finite penalty;
the expensive stability, model-error and family scores only when asked).

What is physics is scored: falls, stalls, divergence and chattering are
statuses of the RolloutResult. An exception raised inside a rollout is not
physics: it is raised again as `RolloutError` (naming the scenario and the
exception), which a study records as a FAIL trial with its text, never as a
scored one. A SIGINT/SIGTERM (`walktune.interrupt`) is checked before each
scenario; an exception that arrives with a pending signal, or that wraps a
KeyboardInterrupt (CasADi's SystemError), is raised as
`walktune.interrupt.Interrupted`.

The rollout is injected, never a global: every function that runs one takes
``rollout=`` (a `Rollout`), and None is the real simulator,
`simulate_rollout`. A study hands the object itself to its worker processes
(`walktune.tuning.study.run_study`) and the CLI takes it as
`walktune.cli.main(argv, rollout=...)`, so the tests' stand-in
(`walktune.testing.fake`, and the fake-rollout CLI `python -m
walktune.testing.cli`) reaches them without any environment switch. The
expensive scores of an injected rollout are physics too (the simulator's),
unless the rollout brings its own stand-ins (`StandInScores`: a test
double's, which is not physics).
"""
from __future__ import annotations

import contextlib
import dataclasses
import functools
import logging
import math
from collections.abc import Mapping, Sequence
from typing import Any, Protocol, runtime_checkable

import walktune
from walktune import interrupt
from walktune.codegen.cache import UnsafeCacheError
from walktune.config import load_initial_states
from walktune.errors import RolloutError
from walktune.plant.variant import Actuation
from walktune.sim.result import RolloutResult
from walktune.tuning.evaluation import (
    COT_PENALTY,
    DOUBLE_SUPPORT_PENALTY,
    FAMILY_SCORES,
    MARGIN_SCORES,
    NOT_WALKING_CAP,
    ON_DEMAND_SCORES,
    PEAK_TORQUE_PENALTY,
    RETURN_MAP_SCORES,
    SATURATED_PENALTY,
    SCORE_NAMES,
    STABILITY_PENALTY,
    STABILITY_SCENARIO_SCORES,
    STABILITY_SCORES,
    STRIDE_SPREAD_PENALTY,
    Evaluation,
    aggregate,
    margin_scores,
    on_demand,
    scenario_metrics,
)
from walktune.tuning.family import family_scores
from walktune.tuning.model_error_score import model_error_score
from walktune.tuning.scenario import Scenario

__all__ = [
    "COT_PENALTY",
    "DOUBLE_SUPPORT_PENALTY",
    "Evaluation",
    "FAMILY_SCORES",
    "MARGIN_SCORES",
    "NOT_WALKING_CAP",
    "ON_DEMAND_SCORES",
    "PEAK_TORQUE_PENALTY",
    "RETURN_MAP_SCORES",
    "SATURATED_PENALTY",
    "SCORE_NAMES",
    "STABILITY_PENALTY",
    "STABILITY_SCENARIO_SCORES",
    "STABILITY_SCORES",
    "STRIDE_SPREAD_PENALTY",
    "Rollout",
    "Scenario",
    "StandInScores",
    "aggregate",
    "evaluate",
    "on_demand",
    "run_scenario",
    "simulate_rollout",
    "stability_of",
    "stability_scenario",
]

log = logging.getLogger(__name__)


class Rollout(Protocol):
    """A rollout: (biped or None, gains, scenario, actuation) -> RolloutResult
    (`simulate_rollout` is the real one; a study hands it to its worker
    processes, so it must pickle)."""

    def __call__(self, biped: Any, gains: Any, scenario: Scenario, actuation: str, /) -> RolloutResult: ...


@runtime_checkable
class StandInScores(Protocol):
    """A rollout that is not physics (a test double, `walktune.testing.fake`)
    and so scores the expensive STABILITY_SCENARIO_SCORES itself, from the stability
    scenario's metrics row (`Evaluation.scenarios`), instead of the
    simulator's return maps and model-error draws."""

    def stand_in_scores(self, row: Mapping[str, Any], names: Sequence[str]) -> dict[str, float]: ...


def simulate_rollout(biped: Any, gains: Any, scenario: Scenario, actuation: str) -> RolloutResult:
    """One rollout with the real simulator (`walktune.simulate`), set up as
    `walktune simulate --initial NAME` does: the named initial state, at
    rest, settled on the ground by the contact points it names.

    biped: a `walktune.Biped` or None (the default biped, built once per
    process); the scenario's slope is converted from degrees to radians.
    """
    if biped is None:
        biped = _default_biped()
    contact = _initial_contacts().get(scenario.initial, ())
    return walktune.simulate(
        biped,
        gains,
        walktune.initial_state(scenario.initial, biped),
        duration=scenario.duration,
        slope=math.radians(scenario.slope_deg),
        actuation=actuation,
        pushes=scenario.pushes,
        **({"robot": scenario.robot} if scenario.robot is not None else {}),
        **({"friction": scenario.friction} if scenario.friction is not None else {}),
        **({"touching": contact} if contact else {}),
        **({"terrain": scenario.ground()} if scenario.terrain else {}),
    )


@functools.lru_cache(maxsize=1)
def _default_biped() -> Any:
    return walktune.Biped.default()


@functools.lru_cache(maxsize=1)
def _initial_contacts() -> dict[str, tuple[str, ...]]:
    return {name: spec.contact for name, spec in load_initial_states().items()}


def run_scenario(
    gains: Any,
    scenario: Scenario,
    *,
    biped: Any = None,
    actuation: Actuation = Actuation.JOINTS,
    rollout: Rollout | None = None,
) -> tuple[dict[str, Any], RolloutResult]:
    """One scenario: (its metrics dict as in `Evaluation.scenarios`, the
    RolloutResult). Raises RolloutError when the rollout raised, Interrupted
    on SIGINT/SIGTERM (module docstring)."""
    run: Rollout = simulate_rollout if rollout is None else rollout
    mode = scenario.actuation or actuation
    interrupt.check()
    try:
        result = run(biped, gains, scenario, mode)
    except Exception as exc:  # not physics: never a scored rollout
        if isinstance(exc, UnsafeCacheError):  # a setup error of the machine, not of the gains
            raise
        signum = interrupt.requested()
        if signum is not None or isinstance(exc.__context__, KeyboardInterrupt):
            raise interrupt.Interrupted(signum if signum is not None else 2) from exc
        raise RolloutError(f"scenario {scenario.name}: the rollout raised {type(exc).__name__}:"
                           f" {' '.join(str(exc).split())}") from exc
    return scenario_metrics(scenario, result.status, result.reason, result.t_end, result.metrics), result


def evaluate(
    gains: Any,
    scenarios: Sequence[Scenario],
    *,
    biped: Any = None,
    actuation: Actuation = Actuation.JOINTS,
    target_speed: float | None = None,
    rollout: Rollout | None = None,
    scores: Sequence[str] = (),
    model_error: Mapping[str, Any] | None = None,
    kernels: Sequence[str] | None = None,
    family: Mapping[str, Any] | None = None,
    stability_method: str | None = None,
) -> Evaluation:
    """Score `gains` (a `walktune.Gains`) on `scenarios`, one rollout each.

    biped: a `walktune.Biped` (None: the default one); actuation: the mode of
    scenarios that do not name one; target_speed: m/s, for speed_error;
    rollout: the rollout function (see the module docstring); scores: the
    ON_DEMAND_SCORES wanted (the stability, family and margin ones; others are ignored); model_error: keyword
    options of `model_error_score` (draws, seed, duration, sigma, stop_below;
    None: its defaults, `StudySpec.model_error_options`); kernels: run
    exactly these compiled kernels (an Evaluation's `kernels`, from this
    machine: `Kernels.pinned`), None: the ones this process has (the
    Evaluation records which ran); family: keyword options of
    `walktune.tuning.family.family_scores` (fall_rate_max, steps_walked_min:
    the bounds of an early stop; `StudySpec.family_options`); stability_method:
    the Jacobian of the stability scores, 'fd' or 'exact' (`StudySpec.stability_method`;
    None: `walktune.stability.scores.stability_scores`' own). Deterministic when the rollout is (and,
    for the real simulator, the kernels are the same). Raises ValueError for
    an empty scenario list, RolloutError when a rollout raised, Interrupted
    on SIGINT/SIGTERM, ConfigError for kernels this machine does not build.
    """
    if not scenarios:
        raise ValueError("evaluate: no scenarios")
    if rollout is not None:  # an injected rollout: no kernels of this machine to record
        return _evaluate(gains, scenarios, biped=biped, actuation=actuation, target_speed=target_speed,
                         rollout=rollout, scores=scores, model_error=model_error, family=family,
                         stability_method=stability_method)

    # imported here: it loads CasADi, which only this needs (start-up speed)
    from walktune.sim.kernels import Kernels

    with contextlib.ExitStack() as stack:
        if kernels is not None:
            stack.enter_context(Kernels.pinned(kernels))
        used = stack.enter_context(Kernels.recording())
        evaluation = _evaluate(gains, scenarios, biped=biped, actuation=actuation, target_speed=target_speed,
                               rollout=rollout, scores=scores, model_error=model_error, family=family,
                               stability_method=stability_method)
    return dataclasses.replace(evaluation, kernels=tuple(sorted(used)))


def _evaluate(gains: Any, scenarios: Sequence[Scenario], *, biped: Any, actuation: Actuation,
              target_speed: float | None, rollout: Rollout | None, scores: Sequence[str],
              model_error: Mapping[str, Any] | None, family: Mapping[str, Any] | None = None,
              stability_method: str | None = None) -> Evaluation:
    runs = [run_scenario(gains, sc, biped=biped, actuation=actuation, rollout=rollout) for sc in scenarios]
    rows = tuple(row for row, _ in runs)
    wanted = [n for n in STABILITY_SCENARIO_SCORES if n in scores]
    extra: dict[str, float] | None = None
    if wanted:
        i = stability_scenario(scenarios)
        sc = scenarios[i]
        if isinstance(rollout, StandInScores):  # a test double's stand-ins, not physics
            extra = rollout.stand_in_scores(rows[i], wanted)
        else:
            extra = stability_of(gains, sc, runs[i][1], rows[i], biped=biped, actuation=sc.actuation or actuation,
                                 names=[n for n in wanted if n != "model_error"], method=stability_method)
            if "model_error" in wanted:
                extra["model_error"] = model_error_score(gains, sc, runs[i][1], rows[i],
                                                         actuation=sc.actuation or actuation,
                                                         **dict(model_error or {}))
    if any(n in scores for n in FAMILY_SCORES):
        extra = dict(extra or {})
        extra.update(family_scores(gains, scenarios, rows, actuation=actuation,
                                   stand_in=getattr(rollout, "stand_in_walker", None), **dict(family or {})))
    margin = [n for n in MARGIN_SCORES if n in scores]
    if margin:  # from the rollouts' metrics: cheap, no stand-in needed
        extra = dict(extra or {})
        extra.update(margin_scores(rows, [res.metrics.get("saturated_fraction") for _, res in runs], names=margin))
    return aggregate(rows, target_speed=target_speed, stability=extra)


def stability_scenario(scenarios: Sequence[Scenario]) -> int:
    """Index of the scenario the stability scores use: the first without pushes, else 0."""
    return next((i for i, s in enumerate(scenarios) if not s.pushes), 0)


def stability_of(gains: Any, scenario: Scenario, result: RolloutResult | None, row: Mapping[str, Any], *,
                 biped: Any, actuation: str, names: Sequence[str], rollout: Rollout | None = None,
                 method: str | None = None) -> dict[str, float]:
    """The asked stability scores (finite floats) of the gait of one
    scenario's rollout `result` (its metrics `row`), from the simulator's
    return maps on the scenario's robot profile (None: the paper's world),
    their Jacobian by `method` ('fd', 'exact'; None: `stability_scores`'
    default); a rollout with stand-in scores
    (`StandInScores`, a test double) gives its own instead."""
    if isinstance(rollout, StandInScores):
        return rollout.stand_in_scores(row, names)
    # imported here: the stability package loads scipy's solvers, which only a stability score needs
    from walktune.stability.scores import stability_scores

    # physics failures (no fixed point) are penalties inside; any other exception is an error, never a score
    # the scenario's ground (a slope:DEG terrain is its line; other terrains are refused at the study's load,
    # `walktune.tuning.spec`: no fixed point on them) and its friction (None: the robot's, else none)
    ground = scenario.ground()
    slope = ground.line_angle if ground is not None else math.radians(scenario.slope_deg)
    friction = math.inf if scenario.friction is None else scenario.friction
    return stability_scores(biped, gains, result, actuation=actuation, slope=slope, names=names, method=method,
                            robot=scenario.robot, friction=friction)
