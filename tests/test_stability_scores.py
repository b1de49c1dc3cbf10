"""The stability scores in studies: spec, evaluate, penalties, the rename."""
from __future__ import annotations

import logging
import math

import pytest

import walktune as wt
from walktune.errors import ConfigError
from walktune.stability.analysis import analyze
from walktune.tuning import evaluate as ev
from walktune.tuning.spec import load_study_spec

STUDY = """
name: st
base_gains: {base}
n_trials: 2
space: {{k_d2@1: {{low: 600, high: 800}}}}
scenarios: [{{initial: fig4, duration: 6}}]
objectives: {objectives}
{constraints}
"""


def _spec(tmp_path, objectives, constraints=""):
    from walktune.config.paths import repo_configs_dir

    p = tmp_path / "s.yaml"
    p.write_text(STUDY.format(base=repo_configs_dir() / "gains" / "table2.yaml", objectives=objectives,
                              constraints=constraints))
    return load_study_spec(p)


def test_stability_metrics_in_a_study(tmp_path):
    spec = _spec(tmp_path, "[{minimize: cot}, {maximize: push_margin}]", "constraints: {floquet_max: {max: 0.8}}")
    assert [o.metric for o in spec.objectives] == ["cot", "push_margin"]
    assert spec.constraints[0].name == "floquet_max.max" and spec.constraints[0].bound == 0.8
    assert spec.on_demand_scores == ("floquet_max", "push_margin")
    assert _spec(tmp_path, "[{minimize: cot}]").on_demand_scores == ()        # nothing expensive unless asked
    with pytest.raises(ConfigError, match="unknown metric"):
        _spec(tmp_path, "[{minimize: floquet}]")


def test_old_stability_name_loads_deprecated_and_keeps_its_identity(tmp_path, caplog):
    with caplog.at_level(logging.WARNING):
        spec = _spec(tmp_path, "[{minimize: cot}]", "constraints: {stability: {max: 0.5}}")
    assert "deprecated" in caplog.text and "stride_spread" in caplog.text
    c = spec.constraints[0]
    assert c.metric == "stride_spread" and c.name == "stability.max"
    # the identity a stored study was written with (the old code's layout), so it still resumes
    assert spec.identity()["constraints"] == [{"name": "stability.max", "metric": "stability", "kind": "max",
                                               "bound": 0.5}]
    new = _spec(tmp_path, "[{minimize: cot}]", "constraints: {stride_spread: {max: 0.5}}")
    assert new.constraints[0].name == "stride_spread.max"


def test_evaluate_computes_stability_scores_only_when_asked(biped, table2):
    sc = ev.Scenario("fig4", 12.0, actuation="ideal")
    plain = ev.evaluate(table2, [sc], biped=biped)
    assert plain.floquet_max is None and "floquet_max" not in plain.scores()
    e = ev.evaluate(table2, [sc], biped=biped, scores=("floquet_max",))
    # against the central differences of the return map (`walktune stability --method fd`'s route), not a
    # number pinned from the code: measured 5e-7 apart (0.2593409 and 0.2593404)
    fd = analyze(biped, table2, wt.initial_state("fig4", biped), actuation="ideal", parts=("floquet",), method="fd")
    assert e.floquet_max == pytest.approx(fd.floquet_max, abs=1e-5)
    assert e.gsn is None and e.scores()["floquet_max"] == e.floquet_max


def test_a_study_scores_floquet_max_exactly_inside_scored_with(biped, table2):
    """The evaluate path (what a study's trial runs) under scored_with('exact'): the exact Jacobian's
    floquet_max, against the central-difference one of the same trial (both reuse DP within 1e-4)."""
    from walktune.stability.scores import scored_with

    sc = ev.Scenario("fig4", 12.0, actuation="ideal")
    fd = ev.evaluate(table2, [sc], biped=biped, scores=("floquet_max",)).floquet_max
    with scored_with("exact"):
        exact = ev.evaluate(table2, [sc], biped=biped, scores=("floquet_max",)).floquet_max
    assert exact == pytest.approx(fd, abs=2e-4) and exact != fd    # another Jacobian, the same multiplier
    with pytest.raises(ValueError, match="expected one of fd, exact"):
        with scored_with("exactly"):
            pass


def test_a_falling_gait_gets_finite_penalties(biped, table2):
    sc = ev.Scenario("fig4", 6.0)                                   # Table II falls in joints
    # (fall_rate and steps_walked are a family's scores: a scenario without one cannot ask for them)
    e = ev.evaluate(table2, [sc], biped=biped, scores=ev.STABILITY_SCENARIO_SCORES + ev.MARGIN_SCORES)
    assert e.survived == 0
    vals = [e.floquet_max, e.gsn, e.push_margin, e.basin]
    assert all(isinstance(v, float) and math.isfinite(v) for v in vals)
    assert vals == [2.0, 1000.0, 0.0, 0.0]


def test_fake_rollout_gives_deterministic_stand_ins():
    from walktune.config.paths import repo_configs_dir
    from walktune.controller.gains import Gains
    from walktune.testing.fake import fake_rollout

    g = Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")
    e = ev.evaluate(g, [ev.Scenario("fig4", 10.0)], scores=("floquet_max", "basin"), rollout=fake_rollout)
    row = e.scenarios[0]
    if row["walked"]:
        assert e.floquet_max == pytest.approx(0.2 + row["stride_spread"]) and e.basin == row["survival"]
    else:
        assert (e.floquet_max, e.basin) == (2.0, 0.0)


def test_compare_shows_floquet_max_and_push_margins_when_asked():
    from walktune.config.paths import repo_configs_dir
    from walktune.controller.gains import Gains
    from walktune.tuning.compare import comparison_scenarios, format_comparison, run_comparison
    from walktune.testing.fake import fake_rollout

    g = Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")
    scs = comparison_scenarios(("fig4",), pushes=True, duration=8.0)
    plain = run_comparison([("a", g)], scs, rollout=fake_rollout)
    assert plain[0].stability is None and "floquet_max" not in format_comparison(plain, scs)
    runs = run_comparison([("a", g)], scs, rollout=fake_rollout, stability=True)
    s = runs[0].summary(scs)
    assert s["floquet_max"] == pytest.approx(0.2 + runs[0].evaluation.scenarios[0]["stride_spread"])
    table = format_comparison(runs, scs)
    assert any(line.split()[:1] == ["floquet_max"] for line in table.splitlines())
    assert "push margin fwd (N)" in table and "push margin bwd (N)" in table


def test_study_with_stability_objective_and_constraint_end_to_end(tmp_path):
    """A Pareto study (cot, push_margin) under floquet_max <= 0.8, on the fake
    rollout and its stand-in scores; then resumed from the same file."""
    from walktune.testing.fake import fake_rollout
    from walktune.tuning.study import run_study

    spec = _spec(tmp_path, "[{minimize: cot}, {maximize: push_margin}]", "constraints: {floquet_max: {max: 0.8}}")
    spec = type(spec)(**{**spec.__dict__, "sampler": "random", "sampler_options": {}})
    storage = str(tmp_path / "studies.log")
    run_study(spec, n_trials=3, storage=storage, progress=False, rollout=fake_rollout)
    result = run_study(spec, n_trials=5, storage=storage, progress=False, rollout=fake_rollout)
    assert (result.n_before, result.n_complete) == (3, 5)
    from walktune.tuning.results import load_study

    study = load_study(spec.name, storage)
    trials = [t for t in study.trials if t.state.name == "COMPLETE"]
    assert len(trials) == 5
    for t in trials:
        s = t.user_attrs["scores"]
        assert {"floquet_max", "push_margin"} <= set(s) and "gsn" not in s      # only what the study names
        assert t.constraints["floquet_max.max"] == pytest.approx(s["floquet_max"] - 0.8)
        assert all(math.isfinite(v) for v in t.values)


def test_old_study_file_runs_and_resumes(tmp_path):
    from walktune.testing.fake import fake_rollout
    from walktune.tuning.results import load_study
    from walktune.tuning.study import run_study

    spec = _spec(tmp_path, "[{minimize: cot}]", "constraints: {stability: {max: 0.5}}")
    spec = type(spec)(**{**spec.__dict__, "sampler": "random", "sampler_options": {}})
    storage = str(tmp_path / "old.log")
    run_study(spec, n_trials=2, storage=storage, progress=False, rollout=fake_rollout)
    again = _spec(tmp_path, "[{minimize: cot}]", "constraints: {stability: {max: 0.5}}")
    again = type(again)(**{**again.__dict__, "sampler": "random", "sampler_options": {}})
    assert run_study(again, n_trials=4, storage=storage, progress=False, rollout=fake_rollout).n_complete == 4
    t = [t for t in load_study(spec.name, storage).trials if t.state.name == "COMPLETE"][-1]
    assert t.constraints["stability.max"] == pytest.approx(t.user_attrs["scores"]["stride_spread"] - 0.5)


# the study file's stability_method ----------------------------------------------

def test_stability_method_is_a_declared_study_field(tmp_path):
    """Default fd (the identity of such studies unchanged); exact is kept and is part of the identity; the
    field's choices are the scores' methods."""
    from walktune.stability.scores import METHODS
    from walktune.tuning.study_schema import STABILITY_METHODS

    assert STABILITY_METHODS == METHODS
    plain = _spec(tmp_path, "[{minimize: floquet_max}]")
    assert plain.stability_method == "fd" and "stability_method" not in plain.identity()
    exact = _spec(tmp_path, "[{minimize: floquet_max}]", "stability_method: exact")
    assert exact.stability_method == "exact" and exact.identity()["stability_method"] == "exact"
    assert _spec(tmp_path, "[{minimize: floquet_max}]", "stability_method: fd").identity() == plain.identity()


def test_a_bad_stability_method_is_one_line_naming_file_field_and_value(tmp_path):
    with pytest.raises(ConfigError) as e:
        _spec(tmp_path, "[{minimize: floquet_max}]", "stability_method: exactly")
    msg = str(e.value)
    assert "\n" not in msg and str(tmp_path / "s.yaml") in msg
    assert "stability_method = 'exactly': expected one of fd, exact, exact_quick; did you mean exact?" in msg
    with pytest.raises(ConfigError, match="stability_method = 3: expected text"):
        _spec(tmp_path, "[{minimize: floquet_max}]", "stability_method: 3")


def test_exact_stability_with_a_robot_profile_is_refused(tmp_path):
    """The rule of `walktune stability --method exact --robot`: the exact tangents model the paper's
    actuators only; the paper's own profile is the paper's world, so exact stays allowed there."""
    with pytest.raises(ConfigError) as e:
        _spec(tmp_path, "[{minimize: floquet_max}]", "robot: human_scale\nstability_method: exact")
    msg = str(e.value)
    assert "\n" not in msg and "stability_method = 'exact'" in msg and "'human_scale'" in msg and "use fd" in msg
    assert _spec(tmp_path, "[{minimize: floquet_max}]", "robot: paper\nstability_method: exact").robot is None
    assert _spec(tmp_path, "[{minimize: floquet_max}]", "robot: human_scale").stability_method == "fd"


@pytest.mark.parametrize("first, then", [("fd", "exact"), ("exact", "exact_quick"), ("exact_quick", "fd")])
def test_a_study_does_not_resume_under_the_other_method(tmp_path, first, then):
    """A journal scored under one stability_method is refused under another (each is part of the identity,
    fd by its absence), with the field named."""
    from walktune.testing.fake import fake_rollout
    from walktune.tuning.study import run_study

    def spec(method):
        extra = "constraints: {floquet_max: {max: 0.8}}" + ("" if method == "fd" else f"\nstability_method: {method}")
        s = _spec(tmp_path, "[{minimize: cot}]", extra)
        return type(s)(**{**s.__dict__, "sampler": "random", "sampler_options": {}})

    storage = str(tmp_path / "m.log")
    run_study(spec(first), n_trials=1, storage=storage, progress=False, rollout=fake_rollout)
    with pytest.raises(ConfigError, match="stability_method"):
        run_study(spec(then), n_trials=2, storage=storage, progress=False, rollout=fake_rollout)


def test_an_exact_quick_journal_of_the_former_rule_does_not_resume(tmp_path, monkeypatch):
    """exact_quick's identity names its rule (`spec.QUICK_RULE`: a symmetric trial's score from the step map
    first), exact's does not; a journal written without it (the stride's rule alone, as the former code wrote
    it) is refused under today's rule with the field named, before a trial runs."""
    from walktune.testing.fake import fake_rollout
    from walktune.tuning.spec import QUICK_RULE, StudySpec
    from walktune.tuning.study import run_study

    def spec():
        s = _spec(tmp_path, "[{minimize: cot}]", "constraints: {floquet_max: {max: 0.8}}\nstability_method: exact_quick")
        return type(s)(**{**s.__dict__, "sampler": "random", "sampler_options": {}})

    assert spec().identity()["stability_rule"] == QUICK_RULE
    assert "stability_rule" not in _spec(tmp_path, "[{minimize: cot}]", "stability_method: exact").identity()
    storage = str(tmp_path / "q.log")
    today = StudySpec.identity
    monkeypatch.setattr(StudySpec, "identity", lambda self: {k: v for k, v in today(self).items()
                                                              if k != "stability_rule"})
    run_study(spec(), n_trials=1, storage=storage, progress=False, rollout=fake_rollout)
    monkeypatch.undo()
    with pytest.raises(ConfigError, match="stability_rule"):
        run_study(spec(), n_trials=2, storage=storage, progress=False, rollout=fake_rollout)


def test_an_exact_quick_journal_of_the_confirming_stride_rule_does_not_resume(tmp_path, monkeypatch):
    """A journal written under the rule before the stride's score dropped its confirming rollout (identity
    `stability_rule: step map first`) is refused under today's (`QUICK_RULE`) with the field named, before a
    trial runs, in a one-line message."""
    from walktune.testing.fake import fake_rollout
    from walktune.tuning.spec import QUICK_RULE, StudySpec
    from walktune.tuning.study import run_study

    def spec():
        s = _spec(tmp_path, "[{minimize: cot}]", "constraints: {floquet_max: {max: 0.8}}\nstability_method: exact_quick")
        return type(s)(**{**s.__dict__, "sampler": "random", "sampler_options": {}})

    assert QUICK_RULE != "step map first"
    storage = str(tmp_path / "r.log")
    today = StudySpec.identity
    monkeypatch.setattr(StudySpec, "identity", lambda self: {**today(self), "stability_rule": "step map first"})
    run_study(spec(), n_trials=1, storage=storage, progress=False, rollout=fake_rollout)
    monkeypatch.undo()
    with pytest.raises(ConfigError, match="stability_rule") as err:
        run_study(spec(), n_trials=2, storage=storage, progress=False, rollout=fake_rollout)
    assert "\n" not in str(err.value)


@pytest.mark.slow
def test_a_study_scored_exactly_agrees_with_central_differences(tmp_path):
    """Three trials (random sampler, seed 3) of a floquet_max-constrained study in `ideal`, run with
    stability_method fd, exact and exact_quick: the same gains; exact's floquet_max within 1e-5 of fd's on
    every trial (both reuse DP within 1e-4 of z*), exact_quick's within its stated bound of exact's
    (`score_point.SCORE_BOUND`: DP kept within 1e-3 of z*), and exact not bit-equal to fd (the exact
    Jacobian did score them)."""
    from walktune.config.paths import repo_configs_dir
    from walktune.stability.sensitivity.score_point import SCORE_BOUND
    from walktune.tuning.results import load_study
    from walktune.tuning.study import run_study

    got = {}
    for method in ("fd", "exact", "exact_quick"):
        p = tmp_path / f"{method}.yaml"
        p.write_text(f"""
name: st_{method}
base_gains: {repo_configs_dir() / "gains" / "table2.yaml"}
actuation: ideal
n_trials: 3
seed: 3
sampler: random
storage: {tmp_path / (method + ".log")}
space: {{k_d2@1: {{low: 600, high: 800}}}}
scenarios: [{{initial: fig4, duration: 10}}]
objectives: [{{minimize: cot}}]
constraints: {{floquet_max: {{max: 0.9}}}}
stability_method: {method}
""")
        spec = load_study_spec(p)
        run_study(spec, workers=1, progress=False)
        trials = load_study(spec.name, spec.storage).trials
        got[method] = [(t.params, t.user_attrs["scores"]["floquet_max"]) for t in trials]
    assert len(got["fd"]) == len(got["exact"]) == len(got["exact_quick"]) == 3
    for (p_fd, f_fd), (p_ex, f_ex), (p_q, f_q) in zip(got["fd"], got["exact"], got["exact_quick"]):
        assert p_fd == p_ex == p_q
        assert 0.0 < f_fd < 1.0                       # every trial walks to a stable fixed point (no penalty)
        assert f_ex == pytest.approx(f_fd, abs=1e-5) and f_ex != f_fd
        assert f_q == pytest.approx(f_ex, abs=SCORE_BOUND)
