"""The scores of a gain set on its scenarios (`Evaluation`), and how the
per-scenario metrics condense into them (`aggregate`).

Every aggregate is a finite float, never NaN (pycma silently replaces NaN
by the median of the population and Optuna's samplers reject it), so a
fall or an unmeasurable quantity is scored with a documented finite
penalty:

- survival: a scenario that walked to its end (status ``walking``) scores 1;
  any other outcome scores ``NOT_WALKING_CAP * t_end / duration``. A fall is
  thus scored by how long the gait lasted (a slope towards walking for the
  search), and walking to the end (1.0) stays clearly better than falling in
  the last second (at most 0.9). A stalled gait (stands or creeps without
  falling) does not count as walking: its score is capped the same way.
- cot: the mean ``cot_positive`` over the scenarios that walked. If none
  walked it is ``COT_PENALTY * (2 - survival_time)``, between 10 and 20:
  far above any walking gait (the paper's 0.19, Asimo's estimated 1.6), and
  still lower for gaits that lasted longer.
- speed: mean forward speed (m/s) over the scenarios that walked (0.0 if
  none did). speed_error: the mean over all scenarios of
  ``|v_i - target_speed|``, where a scenario that did not walk counts as
  0 m/s (so a fall costs about the full target speed); 0.0 without a target.
- stride_spread (called ``stability`` before; the old name is still
  read from study files, with a deprecation message): the mean over the
  scenarios of the simulator's limit-cycle spread (the spread of the state
  at successive right heel strikes); a scenario that did not walk, or whose
  spread is NaN (fewer than three strikes), counts as
  ``STRIDE_SPREAD_PENALTY``.
- double_support: mean fraction over the scenarios that walked (1.0 if none).
- floquet_max, gsn, push_margin, basin (`walktune.stability.scores`): the
  gait's Floquet spectral radius, gait sensitivity norm, smaller push margin
  (N) and basin fraction, on the stability scenario (the first scenario
  without pushes, else the first). Expensive (seconds to a minute), so only
  computed when `evaluate(scores=...)` asks for them (a study asks for those
  its objectives and constraints name); None otherwise. A gait without a
  stable fixed point gets the finite penalties of that module.
- model_error (`walktune.tuning.model_error_score`): the fraction of 20
  seeded draws of the Fig. 12 model error that walk the first 6 s of the
  stability scenario (0 when it did not walk), or of the draws, seed and
  duration that the study's model_error constraint names
  (`evaluate(model_error=...)`). Expensive too (seconds), computed only
  when asked.
- fall_rate, steps_walked (`walktune.tuning.family`): over the randomised
  families of the scenarios that have one (terrain draws, sensor noise,
  model error, push timing; the same draws for every trial), the falls per
  attempted step and the mean steps per episode. Expensive (an episode is
  up to max_steps steps), computed only when asked; early stop with
  `evaluate(family=...)` bounds.
"""
from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from walktune.config.fields import finite_or_none as _finite
from walktune.sim.result import WALKED
from walktune.sim.status import Status
from walktune.tuning.family import FAMILY_SCORES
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
    "aggregate",
    "margin_scores",
    "on_demand",
    "scenario_metrics",
]

#: Survival score of a rollout that did not walk to its end, per unit of
#: the fraction of the duration it lasted.
NOT_WALKING_CAP = 0.9
#: cot when no scenario walked: COT_PENALTY * (2 - survival_time).
COT_PENALTY = 10.0
#: stride_spread of a scenario that did not walk or has no measurable spread.
STRIDE_SPREAD_PENALTY = 10.0
#: The former name of STRIDE_SPREAD_PENALTY.
STABILITY_PENALTY = STRIDE_SPREAD_PENALTY
#: The stability scores of the gait's return map (module docstring; `walktune.stability.scores`' own
#: STABILITY_SCORES): its fixed point's Floquet radius, sensitivity norm, push margin and basin.
RETURN_MAP_SCORES = ("floquet_max", "gsn", "push_margin", "basin")
#: The stability scores of a gain set: the scores computed from the gait of the stability scenario
#: (`walktune.tuning.evaluate.stability_scenario`), the return map's and the fraction of model-error
#: draws that walk (module docstring). Expensive: computed only when asked for.
STABILITY_SCENARIO_SCORES = RETURN_MAP_SCORES + ("model_error",)
#: The actuators' margin scores (module docstring): cheap, but computed only when asked for.
MARGIN_SCORES = ("peak_torque", "saturated")
#: Every score that is computed only when asked for (`evaluate(scores=...)`, a study's objectives and
#: constraints), None otherwise: the stability ones, the randomised families' (FAMILY_SCORES), then the
#: margin ones. A study that names none of them computes none (so a score added here leaves the stored
#: scores of older studies as they were); the order is that of SCORE_NAMES (the stored scores' order).
ON_DEMAND_SCORES = STABILITY_SCENARIO_SCORES + FAMILY_SCORES + MARGIN_SCORES
#: The former name of ON_DEMAND_SCORES (it holds more than the stability scores), for old scripts.
STABILITY_SCORES = ON_DEMAND_SCORES
#: N m: peak_torque when no scenario walked is PEAK_TORQUE_PENALTY * (2 - survival_time), between 1e4
#: and 2e4 N m: far above any walking gait's torques (human_scale's hips are limited to 113 N m).
PEAK_TORQUE_PENALTY = 1.0e4
#: saturated of a scenario that did not walk or has no measured saturated fraction (saturated throughout).
SATURATED_PENALTY = 1.0
#: double support fraction when no scenario walked.
DOUBLE_SUPPORT_PENALTY = 1.0
#: The aggregate scores of an Evaluation, in `Evaluation.scores()` order.
SCORE_NAMES: tuple[str, ...] = ("survived", "survival_time", "cot", "speed", "speed_error", "stride_spread",
                                 "double_support") + ON_DEMAND_SCORES


#: Per-scenario metrics copied from the rollout (when present) into Evaluation; a scenario with a finite
#: friction coefficient also keeps slip_distance (m, both feet, the whole run) and max_friction_ratio.
_KEPT_METRICS = (
    "speed", "cot_positive", "cot_absolute", "double_support", "steps", "step_length",
    "step_period", "peak_torque", "impacts", "ground_pull", "stride_spread",
)


@dataclass(frozen=True)
class Evaluation:
    """The scores of one gain set on a list of scenarios.

    scenarios: per-scenario metrics dicts, in the order of the scenarios
    given, each with 'name', 'status', 'reason', 't_end' (s), 'walked'
    (bool), 'survival' (0-1, see the module docstring) and the rollout's
    metrics (speed m/s, cot_positive, double_support fraction,
    stride_spread, ...), NaN stored as None. The aggregates are finite
    floats, see the module docstring: survived (fraction of scenarios walked
    to the end), survival_time (mean survival), cot, speed (m/s), speed_error
    (m/s), stride_spread, double_support (fraction); floquet_max, gsn,
    push_margin (N), basin, model_error (fraction), fall_rate (falls per
    step), steps_walked (steps), peak_torque (N m, the largest |u| over the
    scenarios that walked), saturated (0-1, the largest per-joint saturated
    fraction of the time, averaged over the scenarios): None unless asked for.
    """

    scenarios: tuple[dict[str, Any], ...]
    survived: float
    survival_time: float
    cot: float
    speed: float
    speed_error: float
    stride_spread: float
    double_support: float
    floquet_max: float | None = None
    gsn: float | None = None
    push_margin: float | None = None
    basin: float | None = None
    model_error: float | None = None
    fall_rate: float | None = None
    steps_walked: float | None = None
    peak_torque: float | None = None
    saturated: float | None = None
    #: the compiled kernels that scored it (`Kernels.recording`: library
    #: names), None for another rollout than the real simulator
    kernels: tuple[str, ...] | None = field(default=None, compare=False)

    def scores(self) -> dict[str, float]:
        """The aggregate scores by name (SCORE_NAMES order; the ON_DEMAND_SCORES
        only when computed)."""
        return {name: getattr(self, name) for name in SCORE_NAMES if getattr(self, name) is not None}

    @property
    def stability(self) -> float:
        """Deprecated name of `stride_spread`."""
        return self.stride_spread

    @property
    def falls(self) -> int:
        """Number of scenarios that fell, diverged or raised (not walking, not stalled)."""
        return sum(1 for s in self.scenarios if s["status"] not in WALKED)


def aggregate(given: Sequence[Mapping[str, Any]], *, target_speed: float | None = None,
              stability: Mapping[str, float] | None = None) -> Evaluation:
    """Condense per-scenario metrics dicts into an Evaluation (module
    docstring); stability: the computed ON_DEMAND_SCORES by name, if any."""
    rows = tuple(dict(r) for r in given)
    n = len(rows)
    walked = [r for r in rows if r["walked"]]
    survival_time = sum(r["survival"] for r in rows) / n

    def mean_walked(key: str) -> float | None:
        vals = [r[key] for r in walked if r.get(key) is not None]
        return sum(vals) / len(vals) if vals else None

    cot = mean_walked("cot_positive")
    speed = mean_walked("speed")
    ds = mean_walked("double_support")
    if target_speed is None:
        speed_error = 0.0
    else:
        speed_error = sum(abs((r.get("speed") or 0.0) - target_speed) if r["walked"] else abs(target_speed)
                          for r in rows) / n
    spread = sum(
        r["stride_spread"] if r["walked"] and r.get("stride_spread") is not None else STRIDE_SPREAD_PENALTY
        for r in rows
    ) / n
    return Evaluation(
        scenarios=rows,
        survived=len(walked) / n,
        survival_time=survival_time,
        cot=cot if cot is not None else COT_PENALTY * (2.0 - survival_time),
        speed=speed if speed is not None else 0.0,
        speed_error=speed_error,
        stride_spread=spread,
        double_support=ds if ds is not None else DOUBLE_SUPPORT_PENALTY,
        **_stability_fields(stability),
    )


def margin_scores(rows: Sequence[Mapping[str, Any]], saturated_fractions: Sequence[Sequence[float] | None], *,
                  names: Sequence[str] = MARGIN_SCORES) -> dict[str, float]:
    """The asked MARGIN_SCORES (module docstring) of the scenarios' metrics
    rows (`Evaluation.scenarios`: walked, survival, peak_torque N m) and their
    rollouts' per-joint saturated fractions (0-1; None when the rollout
    has none)."""
    if len(rows) != len(saturated_fractions):
        raise ValueError(f"margin_scores: {len(rows)} rows but {len(saturated_fractions)} saturated fractions")
    out: dict[str, float] = {}
    if "peak_torque" in names:
        peaks = [r["peak_torque"] for r in rows if r["walked"] and r.get("peak_torque") is not None]
        survival_time = sum(r["survival"] for r in rows) / len(rows)
        out["peak_torque"] = max(peaks) if peaks else PEAK_TORQUE_PENALTY * (2.0 - survival_time)
    if "saturated" in names:
        def one(row: Mapping[str, Any], fractions: Sequence[float] | None) -> float:
            vals = [float(v) for v in fractions or ()]
            if not row["walked"] or not vals or not all(math.isfinite(v) for v in vals):
                return SATURATED_PENALTY
            return max(vals)

        out["saturated"] = sum(one(r, f) for r, f in zip(rows, saturated_fractions)) / len(rows)
    return out


def on_demand(named: Collection[str]) -> tuple[str, ...]:
    """The ON_DEMAND_SCORES among `named` (the metrics a study's objectives and constraints name), in
    ON_DEMAND_SCORES order: the `scores=` that `walktune.tuning.evaluate.evaluate` must compute for it."""
    return tuple(n for n in ON_DEMAND_SCORES if n in named)


def _stability_fields(stability: Mapping[str, float] | None) -> dict[str, Any]:
    """The Evaluation's fields of the computed ON_DEMAND_SCORES."""
    return {k: float(v) for k, v in (stability or {}).items() if k in ON_DEMAND_SCORES}


def scenario_metrics(
    scenario: Scenario, status: str, reason: str, t_end: float, metrics: Mapping[str, Any]
) -> dict[str, Any]:
    """The metrics dict of one scenario's rollout, as in `Evaluation.scenarios` (module docstring)."""
    walked = status == Status.WALKING
    t = _finite(t_end) or 0.0
    survival = 1.0 if walked else NOT_WALKING_CAP * min(max(t / scenario.duration, 0.0), 1.0)
    out: dict[str, Any] = {
        "name": scenario.name,
        "status": str(status),
        "reason": str(reason),
        "t_end": t,
        "walked": walked,
        "survival": survival,
    }
    for key in _KEPT_METRICS:
        if key in metrics:
            out[key] = _finite(metrics[key])
    if scenario.friction is not None and math.isfinite(scenario.friction):  # only then: other rows are as before
        out["slip_distance"] = _finite(sum(metrics.get("slip_distance", (0.0, 0.0))))  # m, both feet, the whole run
        out["max_friction_ratio"] = _finite(metrics.get("max_friction_ratio", float("nan")))
    return out
