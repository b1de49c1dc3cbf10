"""The scores computed only when asked (ON_DEMAND_SCORES and its kinds): each is computed exactly when a study
names it, and a study that names none of them computes none, seen from what the scoring asked of a recording
rollout and from the Evaluation's fields that stay None."""
from __future__ import annotations

import dataclasses

import pytest

from walktune.config.paths import repo_configs_dir
from walktune.controller.gains import Gains
from walktune.stability import scores as return_map
from walktune.testing.fake import RecordingFakeRollout
from walktune.tuning import evaluate as ev
from walktune.tuning.family import Family
from walktune.tuning.results import scoring_options
from walktune.tuning.spec import load_study_spec
from walktune.tuning.study_runtime.trial import evaluate_params

STUDY = """\
name: on_demand
base_gains: tuned_efficient
n_trials: 1
space: {{k_d2@1: {{low: 740, high: 920}}}}
scenarios:
  - {{initial: fig4, duration: 3}}
  - {{initial: fig4, duration: 3, family: {{episodes: 2, max_steps: 5, seed: 1}}}}
objectives: [{{minimize: cot}}]
{top}
constraints:
  survival_time: {{min: 0.5}}
{more}
"""

#: a bound on each on-demand score, so that the study names them all
ALL_NAMED = """\
  floquet_max: {max: 1.0}
  gsn: {max: 100.0}
  push_margin: {min: 0.0}
  basin: {min: 0.0}
  model_error: {min: 0.0}
  fall_rate: {max: 1.0}
  steps_walked: {min: 0.0}
  peak_torque: {max: 10000.0}
  saturated: {max: 1.0}
"""


def _spec(tmp_path, more="", top=""):
    path = tmp_path / "s.yaml"
    path.write_text(STUDY.format(more=more, top=top))
    return load_study_spec(path)


def _computed(e):
    return {n for n in ev.ON_DEMAND_SCORES if getattr(e, n) is not None}


def _expensive_calls(rollout):
    return [c for c in rollout.calls if c[0] != "rollout"]


def test_the_lists_are_the_evaluations_fields_that_stay_none_unless_asked():
    """Enumerated from the dataclass, not from the lists: the score fields whose default is None."""
    lazy = [f.name for f in dataclasses.fields(ev.Evaluation) if f.default is None and f.name in ev.SCORE_NAMES]
    assert tuple(lazy) == ev.ON_DEMAND_SCORES == ev.SCORE_NAMES[-len(lazy):]
    assert ev.ON_DEMAND_SCORES == ev.STABILITY_SCENARIO_SCORES + ev.FAMILY_SCORES + ev.MARGIN_SCORES
    assert ev.RETURN_MAP_SCORES == return_map.STABILITY_SCORES  # the stability package's own list
    assert ev.STABILITY_SCORES == ev.ON_DEMAND_SCORES            # the former name, for old scripts


def test_a_study_naming_none_computes_none(tmp_path):
    spec = _spec(tmp_path)
    assert spec.on_demand_scores == () == spec.stability_scores
    rollout = RecordingFakeRollout()
    e = evaluate_params(spec, {"k_d2@1": 800.0}, rollout=rollout)
    assert rollout.calls == [("rollout", sc.name) for sc in spec.scenarios]   # no return map, no family walker
    assert _computed(e) == set()
    assert tuple(e.scores()) == tuple(n for n in ev.SCORE_NAMES if n not in ev.ON_DEMAND_SCORES)


def test_a_study_naming_all_computes_all_once(tmp_path):
    spec = _spec(tmp_path, ALL_NAMED)
    assert spec.on_demand_scores == ev.ON_DEMAND_SCORES
    rollout = RecordingFakeRollout()
    e = evaluate_params(spec, {"k_d2@1": 800.0}, rollout=rollout)
    assert _computed(e) == set(ev.ON_DEMAND_SCORES)
    assert _expensive_calls(rollout) == [("stand_in_scores", ev.STABILITY_SCENARIO_SCORES), ("stand_in_walker",)]


@pytest.mark.parametrize("name", ev.ON_DEMAND_SCORES)
def test_each_on_demand_score_is_computed_only_when_named(name):
    """Named alone, a score is computed and no other on-demand one (a family's two scores come from the same
    episodes, so naming one gives both); only the stability scenario's scores ask for the return map and the
    model-error draws, only the family's for a walker, and the margin ones need nothing beyond the rollouts."""
    scenarios = [ev.Scenario("fig4", duration=3.0), ev.Scenario("fig4", duration=3.0, name="family",
                                                                family=Family(episodes=2, max_steps=5, seed=1))]
    rollout = RecordingFakeRollout()
    gains = Gains.from_yaml(repo_configs_dir() / "gains" / "tuned_efficient.yaml")
    e = ev.evaluate(gains, scenarios, rollout=rollout, scores=[name])
    family = name in ev.FAMILY_SCORES
    assert _computed(e) == (set(ev.FAMILY_SCORES) if family else {name})
    expected = ([("stand_in_scores", (name,))] if name in ev.STABILITY_SCENARIO_SCORES else []) + (
        [("stand_in_walker",)] if family else [])
    assert _expensive_calls(rollout) == expected
    assert [c for c in rollout.calls if c[0] == "rollout"] == [("rollout", sc.name) for sc in scenarios]



@pytest.mark.parametrize("more, top", [
    ("", ""),
    (ALL_NAMED.replace("model_error: {min: 0.0}", "model_error: {min: 0.5, draws: 3, seed: 2, early_stop: true}"),
     "stability_method: exact"),
])
def test_a_stored_identity_scores_as_its_spec_does(tmp_path, more, top):
    """What `export --check` and a Pareto mark read from a study's stored identity (plain data) is what its
    trials were scored with, from the spec (`evaluate_params`)."""
    spec = _spec(tmp_path, more, top)
    named = {o.metric for o in spec.objectives} | {c.metric for c in spec.constraints}
    assert scoring_options(spec.identity(), named) == {
        "scores": spec.on_demand_scores, "model_error": spec.model_error_options, "family": spec.family_options,
        "stability_method": spec.stability_method}
    if more:  # every option is there to be read
        assert spec.model_error_options == {"draws": 3, "seed": 2, "stop_below": 0.5}
        assert spec.family_options == {"fall_rate_max": 1.0, "steps_walked_min": 0.0}
        assert spec.stability_method == "exact" and spec.on_demand_scores == ev.ON_DEMAND_SCORES
