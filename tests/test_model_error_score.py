"""The study score `model_error` (walktune.tuning.model_error_score): the
fraction of seeded Fig. 12 draws that walk, against the Fig. 12 experiment's
own count; how a study names it; an error in a draw is never a fall."""
from __future__ import annotations

import pytest

from walktune.config import repo_configs_dir
from walktune.controller.gains import Gains
from walktune.sim.status import Status
from walktune.testing.fake import fake_rollout
from walktune.tuning import model_error_score as mes
from walktune.errors import RolloutError
from walktune.tuning.evaluate import Scenario, evaluate, run_scenario

GAINS = repo_configs_dir() / "gains" / "tuned_efficient.yaml"


def test_score_counts_like_the_fig12_experiment():
    """On the simulator, four short draws with a large sigma (so that some
    fall): the score equals walked / trials of
    `walktune.experiments.uncertainty.run_uncertainty` with the same gains,
    start, duration, sigma and seed (its own nominal run and PD rule)."""
    from walktune.experiments.gaits import GaitSpec
    from walktune.experiments.uncertainty import run_uncertainty

    gains = Gains.from_yaml(GAINS)
    sc = Scenario("fig4", 3.0)
    row, result = run_scenario(gains, sc, actuation="joints")
    assert row["walked"]
    score = mes.model_error_score(gains, sc, result, row, actuation="joints", draws=4, sigma=0.3, seed=5)
    ref = run_uncertainty(trials=4, sigma=0.3, seed=5, modes=("joints",), duration=3.0,
                          gait=GaitSpec("x", "", "table2", "fig4", gain_set=gains))["joints"]
    assert score == ref.walked / 4


def test_study_score_uses_other_draws_than_the_library_check():
    from walktune.library.spec import ModelErrorCheck

    assert mes.SEED != ModelErrorCheck().seed and mes.SIGMA == ModelErrorCheck().sigma == 0.1


def test_a_study_names_it_and_evaluate_computes_it_only_then(tmp_path):
    from walktune.tuning.spec import load_study_spec

    path = tmp_path / "s.yaml"
    path.write_text(
        f"name: me\nbase_gains: {GAINS}\nn_trials: 2\nspace: {{th_b: {{low: 80, high: 90}}}}\n"
        "scenarios: [{initial: fig4, duration: 10}]\nobjectives: [{minimize: cot}]\n"
        "constraints: {model_error: {min: 1.0}}\n")
    spec = load_study_spec(path)
    assert spec.on_demand_scores == ("model_error",)
    [c] = spec.constraints
    assert c.metric == "model_error" and c.kind == "min" and c.bound == 1.0
    gains = Gains.from_yaml(GAINS)
    plain = evaluate(gains, [Scenario("fig4")], actuation="joints", rollout=fake_rollout)
    asked = evaluate(gains, [Scenario("fig4")], actuation="joints", rollout=fake_rollout, scores=["model_error"])
    assert plain.model_error is None and "model_error" not in plain.scores()
    # the fake stand-in: the scenario's survival when it walked, else 0
    row = asked.scenarios[0]
    assert asked.model_error == (row["survival"] if row["walked"] else 0.0)
    assert asked.scores()["model_error"] == asked.model_error
    table2 = Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")
    walks = evaluate(table2, [Scenario("fig4")], actuation="joints", rollout=fake_rollout, scores=["model_error"])
    assert walks.scenarios[0]["walked"] and walks.model_error == 1.0
    assert c.value(asked) == pytest.approx(1.0 - asked.model_error)


def test_a_gait_that_does_not_walk_scores_zero_without_draws(monkeypatch):
    monkeypatch.setattr(mes, "run_batch", lambda *a, **k: pytest.fail("no draw may run"))
    row = {"walked": False, "survival": 0.4}
    assert mes.model_error_score(None, Scenario("fig4"), None, row, actuation="joints") == 0.0


def test_a_draw_that_raised_is_an_error_not_a_fall(monkeypatch):
    import walktune.batch.runner as runner

    gains = Gains.from_yaml(GAINS)
    sc = Scenario("fig4", 1.0)
    row, result = run_scenario(gains, sc, actuation="joints")
    real = runner.run_batch

    def one_raises(tasks, workers=1, **kw):
        out = real(tasks[:1], workers=1)
        return out + [runner.RolloutSummary(t.label, Status.ERROR, "ValueError: boom", 0.0, {}) for t in tasks[1:]]

    monkeypatch.setattr(mes, "run_batch", one_raises)
    with pytest.raises(RolloutError, match="boom"):
        mes.model_error_score(gains, sc, result, {**row, "walked": True}, actuation="joints", draws=2)


def test_early_stop_keeps_the_verdict_of_the_full_run_and_stops_at_the_first_fall_it_cannot_take(monkeypatch):
    """stop_below: the draws run in chunks of CHUNK and stop once the bound
    cannot be reached; over many fall patterns the trial is feasible (score
    >= bound) exactly when the full run would be, a feasible score is the
    full run's, and the draws run end with the chunk of the fall that
    decided it."""
    from types import SimpleNamespace

    import numpy as np

    import walktune.batch.runner as runner
    import walktune.tuning.model_error_score as mod

    gains = Gains.from_yaml(GAINS)
    sc = Scenario("fig4", 1.0)
    row, result = run_scenario(gains, sc, actuation="joints")
    pattern: list[bool] = []
    ran: list[int] = []

    def fake_batch(tasks, workers=1, **kw):
        start = len(ran)
        ran.extend(range(start, start + len(tasks)))
        return [runner.RolloutSummary(t.label, Status.WALKING if pattern[start + i] else Status.FELL, "", 1.0, {})
                for i, t in enumerate(tasks)]

    monkeypatch.setattr(mod, "run_batch", fake_batch)
    monkeypatch.setattr(mod, "model_error_tasks", lambda *a, draws, **k: [SimpleNamespace(label=f"d{i}")
                                                                        for i in range(draws)])
    rng = np.random.default_rng(0)
    verdicts = set()
    for _ in range(200):
        pattern[:] = list(rng.random(60) > rng.uniform(0.0, 0.15))
        full = sum(pattern) / 60
        ran.clear()
        score = mes.model_error_score(gains, sc, result, {**row, "walked": True}, actuation="joints", draws=60,
                                      stop_below=0.95)
        assert (score >= 0.95) == (full >= 0.95)
        verdicts.add(full >= 0.95)
        if full >= 0.95:
            assert score == full and len(ran) == 60
        else:
            decisive = [i for i, ok in enumerate(pattern) if not ok][3]   # the 4th fall: 57 of 60 can no longer walk
            assert len(ran) == min(60, (decisive // mes.CHUNK + 1) * mes.CHUNK) and score <= full
    assert verdicts == {True, False}


def test_a_studys_screen_options_reach_every_scoring_of_it(tmp_path, monkeypatch):
    """The model_error constraint's screen options go to model_error_score
    (through `evaluate(model_error=...)`) in the study's trials and again, read from the stored identity, when an
    exported trial is re-checked (`check_export`) or marked on a front
    (`pareto.evaluate_mark`)."""
    from walktune.tuning import pareto
    from walktune.tuning.results import check_export, export_trial, load_study
    from walktune.tuning.spec import load_study_spec
    from walktune.tuning.study import run_study

    from walktune.tuning import evaluate as ev

    seen = []
    real = ev._evaluate

    def recording(*args, **kwargs):  # the options evaluate hands to model_error_score
        options = kwargs["model_error"] or {}
        seen.append({k: options.get(k) for k in ("draws", "seed", "duration", "stop_below")})
        return real(*args, **kwargs)

    monkeypatch.setattr(ev, "_evaluate", recording)
    path = tmp_path / "s.yaml"
    path.write_text(
        f"name: screened\nbase_gains: {GAINS}\nn_trials: 2\nsampler: random\nstorage: {tmp_path / 's.log'}\n"
        "space: {th_b: {low: 80, high: 90}}\nscenarios: [{initial: fig4, duration: 10}]\n"
        "objectives: [{minimize: cot}, {minimize: floquet_max}]\n"
        "constraints: {model_error: {min: 0.95, draws: 60, seed: 1, duration: 10, early_stop: true}}\n")
    spec = load_study_spec(path)
    run_study(spec, progress=False, rollout=fake_rollout)
    want = {"draws": 60, "seed": 1, "duration": 10.0, "stop_below": 0.95}
    assert len(seen) == 2 and all(s == want for s in seen)
    study = load_study("screened", spec.storage)
    trial = study.trials[0]
    out = tmp_path / "t.yaml"
    export_trial(study, trial, out, rollout=fake_rollout)
    seen.clear()
    assert check_export(study, trial, out, rollout=fake_rollout) == {}
    pareto.evaluate_mark(study, Gains.from_yaml(out), label="t", source=str(out), rollout=fake_rollout)
    assert seen == [want, want]
