"""The Pareto front of a multi-objective study, and gain sets placed beside it.

A trial is on the front when it is COMPLETE, feasible (every recorded
constraint <= 0, Optuna's convention; `walktune.tuning.results.is_feasible`)
and no other such trial dominates it: q dominates p when q is at least as
good in every objective and strictly better in one, "better" following each
objective's direction (minimize / maximize). Trials with equal values do not
dominate each other: both stay on the front.

The values are the trials' unpenalized scores (user attr 'scores', by the
objectives' metric names); for a feasible trial they equal its Optuna
values (`walktune.tuning.study.penalized_values` adds nothing).

A mark is a gain file evaluated on the study's own scenarios, target speed,
actuation (unless the mark names another mode) and expensive stability
scores (`walktune.tuning.evaluate.evaluate`), and judged against the study's
own constraints, so that it sits on the same axes as the trials.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from walktune.errors import ConfigError
from walktune.plots import _figure, _save
from walktune.tuning.evaluate import evaluate
from walktune.tuning.results import is_feasible, scoring_options, study_scenarios
from walktune.tuning.spec import Constraint
from walktune.plant.variant import Actuation

__all__ = [
    "Front",
    "FrontPoint",
    "Mark",
    "evaluate_mark",
    "mark_scenarios",
    "non_dominated",
    "pareto_front",
    "plot_front",
]

_ALIASES = {"stability": "stride_spread", "survival": "survival_time"}


def non_dominated(points: Sequence[Sequence[float]], directions: Sequence[str]) -> list[int]:
    """Indices (ascending) of the non-dominated rows of `points` (n, m), each
    column minimized or maximized as `directions` (m,) says.

    Sort-and-sweep: rows in lexicographic order of their minimization
    values; a row can only be dominated by one before it, and if it is, it
    is dominated by one already kept (domination is transitive), so each row
    is checked against the kept rows only.
    """
    signs = []
    for d in directions:
        if d not in ("minimize", "maximize"):
            raise ValueError(f"non_dominated: direction {d!r}: expected 'minimize' or 'maximize'")
        signs.append(1.0 if d == "minimize" else -1.0)
    rows = [tuple(s * float(v) for s, v in zip(signs, p)) for p in points]
    for i, r in enumerate(rows):
        if len(r) != len(signs) or not all(math.isfinite(v) for v in r):
            raise ValueError(f"non_dominated: row {i} = {points[i]!r}: expected {len(signs)} finite values")
    kept: list[int] = []
    for i in sorted(range(len(rows)), key=lambda k: rows[k]):
        r = rows[i]
        if not any(all(a <= b for a, b in zip(rows[k], r)) and rows[k] != r for k in kept):
            kept.append(i)
    return sorted(kept)


@dataclass(frozen=True)
class FrontPoint:
    """A COMPLETE trial: number, values (m,) by objective (unpenalized scores,
    the objectives' units), feasible, params (flat names, degrees)."""

    number: int
    values: tuple[float, ...]
    feasible: bool
    params: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class Front:
    """A study's trials and front: study name, metrics (m,) and directions
    (m,) of its objectives, every COMPLETE trial, and the numbers of the
    trials on the feasible front, ordered by the first objective."""

    study: str
    metrics: tuple[str, ...]
    directions: tuple[str, ...]
    trials: tuple[FrontPoint, ...]
    front: tuple[int, ...]

    @property
    def front_points(self) -> list[FrontPoint]:
        by_number = {t.number: t for t in self.trials}
        return [by_number[n] for n in self.front]

    @property
    def n_feasible(self) -> int:
        return sum(t.feasible for t in self.trials)


def _identity(study: Any) -> Mapping[str, Any]:
    attrs = study.user_attrs.get("walktune")
    if not attrs:
        raise ConfigError(f"STUDY = {study.study_name!r}: not a walktune study (no 'walktune' study attr)")
    return attrs["identity"]


def _objective_metrics(study: Any) -> tuple[tuple[str, ...], tuple[str, ...]]:
    identity = _identity(study)
    objectives = identity.get("objectives", [])
    if len(objectives) < 2:
        metric = next(iter(objectives[0].values())) if objectives else "?"
        raise ConfigError(f"STUDY = {study.study_name!r}: has a single objective ({metric}); a Pareto front needs"
                          " two or more (e.g. objectives: [{minimize: cot}, {maximize: push_margin}])")
    directions = tuple(next(iter(o)) for o in objectives)
    metrics = tuple(_ALIASES.get(m, m) for o in objectives for m in o.values())
    return metrics, directions


def _trial_values(trial: Any, metrics: Sequence[str]) -> tuple[float, ...]:
    scores = {_ALIASES.get(k, k): v for k, v in trial.user_attrs.get("scores", {}).items()}
    if all(m in scores for m in metrics):
        return tuple(float(scores[m]) for m in metrics)
    return tuple(float(v) for v in trial.values)  # a trial recorded without scores: its Optuna values


def pareto_front(study: Any) -> Front:
    """The trials and feasible front of a multi-objective walktune study (module
    docstring). A single-objective study raises ConfigError."""
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.trial import TrialState

    metrics, directions = _objective_metrics(study)
    trials = tuple(
        FrontPoint(t.number, _trial_values(t, metrics), is_feasible(t), dict(t.params))
        for t in sorted(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)), key=lambda t: t.number)
    )
    feasible = [t for t in trials if t.feasible]
    keep = non_dominated([t.values for t in feasible], directions)
    front = sorted((feasible[i] for i in keep), key=lambda t: (t.values, t.number))
    return Front(study.study_name, metrics, directions, trials, tuple(t.number for t in front))


@dataclass(frozen=True)
class Mark:
    """A gain set placed on a front: label, source file, actuation mode it was
    run in, values (m,) by objective, feasible under the study's constraints,
    constraints {name: value, <= 0 holds}, walked (every scenario walked to
    its end), start: the one start it was run from (None: all the study's),
    the Evaluation."""

    label: str
    source: str
    actuation: str
    values: tuple[float, ...]
    feasible: bool
    constraints: Mapping[str, float]
    walked: bool
    evaluation: Any = field(repr=False, default=None)
    start: str | None = None


def mark_scenarios(study: Any, *, start: str | None = None, label: str = "") -> tuple[Any, ...]:
    """The scenarios a mark is scored on: all the study's, or (start given)
    those from that initial state; ConfigError naming the study's starts
    when it has none from `start`."""
    scenarios = study_scenarios(study)
    if start is None:
        return scenarios
    picked = tuple(sc for sc in scenarios if sc.initial == start)
    if not picked:
        starts = ", ".join(sorted({sc.initial for sc in scenarios}))
        raise ConfigError(f"mark {label!r}: start {start!r} is not a start of study {study.study_name}"
                          f" (its starts: {starts})")
    return picked


def evaluate_mark(study: Any, gains: Any, *, label: str, source: str = "", actuation: str | None = None,
                  start: str | None = None, rollout: Any = None) -> Mark:
    """Evaluate `gains` (a `walktune.Gains`) as the study's trials were
    (module docstring); actuation: None for the study's mode, or 'ideal' /
    'joints'; start: None for every start of the study, or the initial state
    of one of its scenarios (e.g. 'fig5': the paper's joints gait walks only
    from there), scored on that scenario alone; rollout: the rollout
    function (None: the real simulator)."""

    scenarios = mark_scenarios(study, start=start, label=label)

    identity = _identity(study)
    metrics, _ = _objective_metrics(study)
    constraints = [Constraint(c["name"], _ALIASES.get(c["metric"], c["metric"]), c["kind"], float(c["bound"]))
                   for c in identity.get("constraints", [])]
    named = set(metrics) | {c.metric for c in constraints}
    mode = Actuation(actuation or identity["actuation"])
    evaluation = evaluate(gains, scenarios, actuation=mode, target_speed=identity.get("target_speed"),
                          rollout=rollout, **scoring_options(identity, named))
    values = {c.name: c.value(evaluation) for c in constraints}
    return Mark(label, source, mode, tuple(float(getattr(evaluation, m)) for m in metrics),
                all(v <= 0 for v in values.values()), values, evaluation.survived == 1.0, evaluation, start)


_LABELS = {"cot": "cot_positive (mean over the starts)", "push_margin": "push margin, N (smaller of fwd/bwd)",
           "floquet_max": "floquet_max (spectral radius)", "speed": "speed, m/s"}
_MARKERS = ("*", "D", "s", "^", "v", "P", "X", "h")
#: Mark colours: the front is red, so no red among them.
_COLOURS = ("tab:blue", "tab:green", "tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def plot_front(front: Front, path: str | os.PathLike, *, marks: Sequence[Mark] = (), title: str = "",
               dpi: int = 90) -> Path:
    """Draw the first two objectives of `front` to a PNG at `path` (written
    atomically): every COMPLETE trial (feasible: grey dots, infeasible: light
    crosses), the front (red, joined in order of the first objective), and
    each mark (filled when feasible, hollow when not, listed but not drawn
    when it did not walk from every start: its scores are penalties)."""
    fig = _figure((6.4, 4.6))
    ax = fig.add_subplot(1, 1, 1)
    feas = [t.values for t in front.trials if t.feasible]
    infeas = [t.values for t in front.trials if not t.feasible]
    if infeas:
        ax.scatter([v[0] for v in infeas], [v[1] for v in infeas], marker="x", s=14, color="0.8",
                   label=f"infeasible trials ({len(infeas)})")
    if feas:
        ax.scatter([v[0] for v in feas], [v[1] for v in feas], s=16, color="0.45",
                   label=f"feasible trials ({len(feas)})")
    pts = [t.values for t in front.front_points]
    if pts:
        ax.plot([v[0] for v in pts], [v[1] for v in pts], "o-", color="tab:red", ms=5, lw=1.2,
                label=f"Pareto front ({len(pts)})")
    shown = list(feas)
    for k, m in enumerate(marks):
        state = "" if m.feasible else (" - did not walk every start" if not m.walked else " - infeasible")
        where = f", from {m.start} only" if m.start else ""
        label = f"{m.label} [{m.actuation}{where}]{state}"
        if not m.walked:
            ax.plot([], [], linestyle="none", marker=_MARKERS[k % len(_MARKERS)], color="k", mfc="none",
                    label=label + " (not drawn)")
            continue
        color = _COLOURS[k % len(_COLOURS)]
        ax.plot([m.values[0]], [m.values[1]], linestyle="none", marker=_MARKERS[k % len(_MARKERS)], ms=11,
                color=color, mfc=color if m.feasible else "none", mew=1.6, label=label)
        shown.append(m.values)
    if shown:  # frame the feasible trials and the marks, not the penalized falls
        xs, ys = [v[0] for v in shown], [v[1] for v in shown]
        for setter, lo, hi in ((ax.set_xlim, min(xs), max(xs)), (ax.set_ylim, min(ys), max(ys))):
            pad = 0.08 * (hi - lo) or 0.05 * (abs(hi) or 1.0)
            setter(lo - pad, hi + pad)
    ax.set_xlabel(f"{_LABELS.get(front.metrics[0], front.metrics[0])} ({front.directions[0]})")
    ax.set_ylabel(f"{_LABELS.get(front.metrics[1], front.metrics[1])} ({front.directions[1]})")
    extra = f"; front over all {len(front.metrics)} objectives" if len(front.metrics) > 2 else ""
    ax.set_title(title or f"{front.study}: {len(front.trials)} trials, {front.n_feasible} feasible{extra}",
                 fontsize=10)
    if not feas:
        ax.text(0.5, 0.5, "no feasible trial", transform=ax.transAxes, ha="center", color="tab:red")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return _save(fig, path, dpi)
