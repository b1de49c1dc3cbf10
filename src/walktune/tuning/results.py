"""Reading finished studies: listing, best trials, export to a gain file.

Everything here works from the storage alone (the study user attr
'walktune' written by `walktune.tuning.study.open_study`), so a study can be
inspected and exported without its study file.

Best trials: for one objective, the best FEASIBLE COMPLETE trial (Optuna's
`study.best_trial`, which respects the constraints); for several, the
feasible Pareto front (`study.best_trials`). When no trial is feasible,
`best_trials` returns the COMPLETE trial with the smallest total violation,
flagged infeasible.
"""
from __future__ import annotations

import math
import os
from collections import Counter
from collections.abc import Collection, Mapping
from dataclasses import dataclass, replace
from typing import Any

from walktune.config.fields import did_you_mean
from walktune.controller.gains import Gains
from walktune.errors import ConfigError
from walktune.robot import robot_from_dict
from walktune.sim.result import Push
from walktune.tuning.evaluate import Scenario, evaluate, on_demand
from walktune.tuning.family import Family
from walktune.tuning.scored_by import ATTR, notes, runnable_here
from walktune.tuning.spec import family_bounds, screen_kwargs
from walktune.tuning.study_runtime.dashboard_compat import named_constraints
from walktune.tuning.study_runtime.storage import open_storage, redact, storage_label
from walktune.tuning.study_runtime.worker import check_rollout
from walktune.version import version as walktune_version

__all__ = [
    "StudyRow",
    "best_trials",
    "CheckReport",
    "check_export",
    "check_report",
    "convergence",
    "export_trial",
    "is_feasible",
    "list_studies",
    "load_study",
    "pick_trial",
    "scoring_options",
    "study_base_gains",
    "study_scenarios",
    "trial_gains",
    "trial_summary",
]


@dataclass(frozen=True)
class StudyRow:
    """One study of a storage: name, directions, trial counts by state name,
    the best trials' (number, values, feasible) or (), sampler name."""

    name: str
    directions: tuple[str, ...]
    counts: dict[str, int]
    best: tuple[tuple[int, tuple[float, ...], bool], ...]
    sampler: str
    objectives: tuple[str, ...]


def load_study(name: str, storage: str | None = None) -> Any:
    """The Optuna study `name` in `storage` (None: the default); a missing
    storage or study raises ConfigError (listing the studies there)."""
    # imported here: it loads Optuna, which only this needs (start-up speed)
    import optuna

    backend = open_storage(storage, create=False)
    try:
        return optuna.load_study(study_name=name, storage=backend, sampler=optuna.samplers.RandomSampler())
    except KeyError:
        names = sorted(s.study_name for s in optuna.get_all_study_summaries(backend, include_best_trial=False))
        known = f" (studies there: {', '.join(names)})" if names else " (it holds no study)"
        raise ConfigError(f"STUDY = {name!r}: no such study in {redact(storage_label(storage))}{known}"
                          + did_you_mean(name, names)) from None


def _attrs(study: Any) -> dict[str, Any]:
    attrs = study.user_attrs.get("walktune")
    if not attrs:
        raise ConfigError(f"study {study.study_name!r}: not a walktune study (no 'walktune' study attr)")
    return attrs


def is_feasible(trial: Any) -> bool:
    return all(c <= 0 for c in trial.constraints.values())


def _violation(trial: Any) -> float:
    return sum(max(0.0, c) for c in named_constraints(trial).values())


def best_trials(study: Any) -> tuple[list[Any], bool]:
    """(best trials, feasible) of a study (module docstring); ([], True) when
    no trial is COMPLETE."""
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.trial import TrialState

    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if not complete:
        return [], True
    feasible = [t for t in complete if is_feasible(t)]
    if not feasible:
        return [min(complete, key=lambda t: (_violation(t), t.number))], False
    if len(study.directions) == 1:
        return [study.best_trial], True
    return sorted(study.best_trials, key=lambda t: t.number), True


def list_studies(storage: str | None = None) -> list[StudyRow]:
    """The studies of a storage, with counts and best trials."""
    # imported here: it loads Optuna, which only this needs (start-up speed)
    import optuna

    backend = open_storage(storage, create=False)
    rows = []
    for summary in optuna.get_all_study_summaries(backend, include_best_trial=False):
        study = optuna.load_study(study_name=summary.study_name, storage=backend,
                                  sampler=optuna.samplers.RandomSampler())
        counts = Counter(t.state.name for t in study.get_trials(deepcopy=False))
        best, feasible = best_trials(study)
        identity = study.user_attrs.get("walktune", {}).get("identity", {})
        objectives = tuple(next(iter(o.values())) for o in identity.get("objectives", []))
        rows.append(StudyRow(
            name=summary.study_name,
            directions=tuple(d.name.lower() for d in study.directions),
            counts=dict(counts),
            best=tuple((t.number, tuple(t.values), feasible) for t in best),
            sampler=identity.get("sampler", "?"),
            objectives=objectives,
        ))
    return sorted(rows, key=lambda r: r.name)


def pick_trial(study: Any, number: int | None) -> Any:
    """Trial `number` (must be COMPLETE), or the single best feasible trial."""
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.trial import TrialState

    if number is not None:
        trials = [t for t in study.get_trials(deepcopy=False) if t.number == number]
        if not trials:
            raise ConfigError(f"--trial = {number}: study {study.study_name!r} has no trial {number}")
        if trials[0].state != TrialState.COMPLETE:
            raise ConfigError(f"--trial = {number}: trial {number} is {trials[0].state.name}, not COMPLETE")
        return trials[0]
    best, feasible = best_trials(study)
    if not best:
        raise ConfigError(f"study {study.study_name!r}: no COMPLETE trial yet")
    if not feasible:
        raise ConfigError(
            f"study {study.study_name!r}: no feasible trial (the least infeasible is #{best[0].number});"
            " pass --trial N to export it anyway"
        )
    if len(best) > 1:
        numbers = ", ".join(str(t.number) for t in best)
        raise ConfigError(
            f"study {study.study_name!r} has several objectives: choose a trial of the Pareto front with"
            f" --trial N (one of {numbers})"
        )
    return best[0]


def study_scenarios(study: Any) -> tuple[Scenario, ...]:
    """The scenarios the study's trials were scored on."""
    out = []
    identity = _attrs(study)["identity"]
    robot = None
    if identity.get("robot") is not None:  # the study's robot profile, rebuilt from the storage
        robot = robot_from_dict(identity["robot"], f"study {study.study_name}: robot")
    for d in identity["scenarios"]:
        pushes = tuple(Push(t_start=p["at"], duration=p["duration"], fx=p["force"]) for p in d.get("pushes", []))
        family = None
        if d.get("family") is not None:
            family = Family.from_dict(d["family"])
        out.append(Scenario(d["initial"], d["duration"], d.get("slope", 0.0), pushes, d.get("actuation"),
                            name=d["name"], terrain=d.get("terrain", ""), robot=robot, family=family,
                            friction=None if d.get("friction") is None else float(d["friction"])))
    return tuple(out)


def study_base_gains(study: Any) -> Any:
    """The study's base gains (a `walktune.Gains`), rebuilt exactly from the storage."""
    return Gains.from_dict(_attrs(study)["identity"]["base_gains"], source=f"study {study.study_name}: base gains")


def trial_gains(study: Any, trial: Any) -> Any:
    """The full gain set of a trial: the base gains with the trial's params."""
    gains = study_base_gains(study).with_values(trial.params, source=f"study {study.study_name}, trial {trial.number}")
    return replace(gains, name=f"{study.study_name}-trial{trial.number}",
                   description=f"trial {trial.number} of the walktune study {study.study_name}")


def trial_summary(study: Any, trial: Any) -> dict[str, Any]:
    """Plain data about a COMPLETE trial: number, values, feasible, constraints,
    params, scores, per-scenario statuses."""
    identity = _attrs(study)["identity"]
    return {
        "trial": trial.number,
        "values": list(trial.values),
        "objectives": identity["objectives"],
        "feasible": is_feasible(trial),
        "constraints": named_constraints(trial),
        "params": dict(trial.params),
        "scores": dict(trial.user_attrs.get("scores", {})),
        "scenarios": [
            {k: s.get(k) for k in ("name", "status", "t_end", "speed", "cot_positive", "double_support")}
            for s in trial.user_attrs.get("scenarios", [])
        ],
    }


def export_trial(study: Any, trial: Any, path: str | os.PathLike, *, storage: str | None = None,
                 rollout: Any = None) -> dict[str, Any]:
    """Write a trial's full gain set to `path` (the configs/gains layout) with
    provenance; returns the provenance mapping.

    provenance: study, storage, trial, values, feasible, constraints, scores,
    params, seed, sampler, actuation, target_speed, scenarios, robot (the profile, when the study has
    one), base gains
    file, study file, walktune version. rollout: the rollout in use; a study
    scored by another one (the fake rollout) raises ConfigError.
    """
    check_rollout(study, rollout)
    attrs = _attrs(study)
    identity = attrs["identity"]
    provenance = {
        "study": study.study_name,
        "storage": redact(storage_label(storage)),
        "trial": trial.number,
        "values": list(trial.values),
        "objectives": identity["objectives"],
        "feasible": is_feasible(trial),
        "constraints": named_constraints(trial),
        "scores": dict(trial.user_attrs.get("scores", {})),
        "params": dict(trial.params),
        "seed": identity["seed"],
        "sampler": identity["sampler"],
        "actuation": identity["actuation"],
        "target_speed": identity["target_speed"],
        "scenarios": identity["scenarios"],
        "base_gains": attrs.get("base_gains_path"),
        "study_file": attrs.get("source"),
        "walktune_version": walktune_version(),
    }
    if identity.get("robot") is not None:  # the robot profile the trial was scored on
        provenance["robot"] = identity["robot"]
    trial_gains(study, trial).to_yaml(path, provenance=provenance)
    return provenance


def scoring_options(identity: Mapping[str, Any], named: Collection[str]) -> dict[str, Any]:
    """The keyword options of `evaluate` that score gains as the trials of the study with this stored identity
    (`StudySpec.identity`) were, as `walktune.tuning.study_runtime.trial.evaluate_params` takes them from the
    spec: scores, the on-demand scores among `named` (the metrics its objectives and constraints name);
    model_error and family, the options its constraints give the model-error screen and the families' early
    stop; stability_method, its fixed point's Jacobian (fd when the identity names none)."""
    constraints = identity.get("constraints", [])
    return {"scores": on_demand(named), "model_error": screen_kwargs(constraints),
            "family": family_bounds(constraints), "stability_method": identity.get("stability_method", "fd")}


@dataclass(frozen=True)
class CheckReport:
    """The outcome of `check_report`: diffs {score name: (stored,
    re-simulated)} of every score that differs (exact comparison; {}: the
    file reproduces the trial), pinned (re-simulated with exactly the
    kernels that scored the trial; None: not the real simulator), notes (why it may differ:
    `walktune.tuning.scored_by.notes`)."""

    diffs: dict[str, tuple]
    pinned: bool | None
    notes: tuple[str, ...]


def check_report(study: Any, trial: Any, path: str | os.PathLike, *, rollout: Any = None) -> CheckReport:
    """Re-simulate an exported gain file on the study's scenarios, with the
    kernels that scored the trial (its `scored_by` record, this machine's
    when they cannot be run here), and compare with the trial's scores."""
    identity = _attrs(study)["identity"]
    named = {m for o in identity.get("objectives", []) for m in o.values()}
    named |= {c.get("metric") for c in identity.get("constraints", [])}
    real = rollout is None  # the real simulator (an injected rollout has no kernels to pin)
    stored_by = trial.user_attrs.get(ATTR)
    why = tuple(notes(stored_by)) if real else ()
    pin = stored_by["kernels"] if real and runnable_here(stored_by) else None
    evaluation = evaluate(Gains.from_yaml(path), study_scenarios(study), actuation=identity["actuation"],
                          target_speed=identity["target_speed"], rollout=rollout, kernels=pin,
                          **scoring_options(identity, named))
    # scores stored before the rename of `stability` to `stride_spread`
    stored = {("stride_spread" if k == "stability" else k): v for k, v in trial.user_attrs.get("scores", {}).items()}
    new = evaluation.scores()
    diffs = {k: (stored.get(k), new.get(k)) for k in sorted(set(stored) | set(new)) if stored.get(k) != new.get(k)}
    return CheckReport(diffs=diffs, pinned=(pin is not None) if real else None, notes=why)


def check_export(study: Any, trial: Any, path: str | os.PathLike, *, rollout: Any = None) -> dict[str, tuple]:
    """Re-simulate an exported gain file on the study's scenarios and compare
    with the trial: {score name: (stored, re-simulated)} for every score that
    differs (exact comparison); {} when the file reproduces the trial
    (`check_report`, which also says with which kernels and why a
    difference may be round-off)."""
    return check_report(study, trial, path, rollout=rollout).diffs


def convergence(study: Any) -> tuple[list[int], list[float]]:
    """Best feasible value so far against the number of COMPLETE trials
    (single-objective studies): (1, 2, ..., n), best value after each
    (NaN until the first feasible trial)."""
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.trial import TrialState

    if len(study.directions) != 1:
        raise ConfigError(f"study {study.study_name!r}: convergence needs a single objective")
    minimize = study.directions[0].name == "MINIMIZE"
    best, xs, ys = math.nan, [], []
    complete = sorted(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)),
                      key=lambda t: (t.datetime_complete or t.datetime_start, t.number))
    for i, t in enumerate(complete, start=1):
        if is_feasible(t) and (math.isnan(best) or (t.value < best if minimize else t.value > best)):
            best = t.value
        xs.append(i)
        ys.append(best)
    return xs, ys
