"""One trial: scoring a parameter set and recording it in an Optuna trial.


A trial samples the space, builds the gains (`Gains.with_values` on the
study's base gains), scores them with `walktune.tuning.evaluate.evaluate`
on the study's scenarios, and records:
- its values: the objectives, each plus ``PENALTY_WEIGHT`` times the total
  constraint violation (``sum(max(0, c))``; subtracted for a maximized
  objective). A feasible trial's values are thus exactly its objectives;
  an infeasible one is worse by its violation, which gives samplers that
  ignore constraints (random, CMA-ES, pycma) the way back to feasibility;
- its constraints through Optuna's constraint mechanism
  (`Trial.set_constraint`, which in Optuna 5 replaces the deprecated
  ``constraints_func``; TPE and NSGA-II use them, `study.best_trial(s)`
  keeps feasible trials only);
- user attrs: 'scores' (the Evaluation's aggregate scores, unpenalized),
  'scenarios' (per-scenario metrics), 'violation', 'scored_by' (the
  kernels, walktune version and simulator options that scored it:
  `walktune.tuning.scored_by`; real simulator only).
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from walktune.errors import WalktuneError
from walktune.tuning.evaluate import Evaluation, Rollout, evaluate
from walktune.tuning.scored_by import ATTR, record
from walktune.tuning.spec import StudySpec
from walktune.tuning.study_runtime.dashboard_compat import record_dashboard_constraints

__all__ = ["PENALTY_WEIGHT", "TrialObjective", "evaluate_params", "penalized_values", "record_evaluation"]

#: Weight of the total constraint violation added to a trial's values.
PENALTY_WEIGHT = 10.0


def penalized_values(spec: StudySpec, evaluation: Evaluation) -> tuple[list[float], dict[str, float], float]:
    """(values to tell, constraint values by name, total violation).

    values: one per objective, the objective plus PENALTY_WEIGHT * violation
    (minus for maximized objectives); all finite.
    """
    constraints = {c.name: c.value(evaluation) for c in spec.constraints}
    violation = sum(max(0.0, v) for v in constraints.values())
    values = []
    for o in spec.objectives:
        v = o.value(evaluation)
        values.append(v + PENALTY_WEIGHT * violation if o.direction == "minimize" else v - PENALTY_WEIGHT * violation)
    if not all(math.isfinite(v) for v in values + list(constraints.values())):
        raise WalktuneError(f"non-finite score {values} {constraints}: a bug in walktune.tuning.evaluate")
    return values, constraints, violation


def record_evaluation(trial: Any, spec: StudySpec, evaluation: Evaluation) -> list[float]:
    """Store an Evaluation in an Optuna Trial (module docstring); returns its values."""
    values, constraints, violation = penalized_values(spec, evaluation)
    trial.set_user_attr("scores", evaluation.scores())
    trial.set_user_attr("scenarios", list(evaluation.scenarios))
    trial.set_user_attr("violation", violation)
    if evaluation.kernels is not None:  # which kernels scored it: `export --check` runs the same

        trial.set_user_attr(ATTR, record(evaluation.kernels))
    for name, value in constraints.items():
        trial.set_constraint(name, value)
    record_dashboard_constraints(trial, constraints)  # the list optuna-dashboard reads (tuning.study_runtime.dashboard_compat)
    return values


def evaluate_params(
    spec: StudySpec, params: Mapping[str, float], *, rollout: Rollout | None = None, biped: Any = None
) -> Evaluation:
    """Score the base gains with `params` (flat names, angles in degrees) on the spec's scenarios."""
    gains = spec.base_gains.with_values(dict(params), source=f"{spec.source}: trial params")
    return evaluate(gains, spec.scenarios, biped=biped, actuation=spec.actuation,
                    target_speed=spec.target_speed, rollout=rollout, scores=spec.on_demand_scores,
                    model_error=spec.model_error_options, family=spec.family_options,
                    stability_method=spec.stability_method)


class TrialObjective:
    """The objective function given to `study.optimize` (picklable)."""

    def __init__(self, spec: StudySpec, rollout: Rollout | None = None) -> None:
        self.spec = spec
        self.rollout = rollout

    def __call__(self, trial: Any) -> list[float] | float:
        params = {p.name: trial.suggest_float(p.name, p.low, p.high, log=p.log) for p in self.spec.space.parameters}
        values = record_evaluation(trial, self.spec, evaluate_params(self.spec, params, rollout=self.rollout))
        return values if self.spec.multi_objective else values[0]
