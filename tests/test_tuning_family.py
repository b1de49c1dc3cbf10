"""Randomised scenario families in studies: common random numbers, fall_rate / steps_walked, early stop."""
from __future__ import annotations

from dataclasses import dataclass

import pytest

from walktune.errors import ConfigError
from walktune.robustness.episodes import Episode, EpisodeResult
from walktune.testing.bernoulli import BernoulliWalker
from walktune.testing.fake import fake_rollout
from walktune.tuning.evaluate import Scenario, evaluate
from walktune.tuning.family import Family, family_scores
from walktune.tuning.spec import load_study_spec
from walktune.tuning.study_runtime.trial import evaluate_params

_STUDY = """\
name: robust
base_gains: tuned_efficient
n_trials: 4
space:
  k_d2@1: {low: 740, high: 920}
scenarios:
  - {initial: fig4, duration: 8}
  - initial: fig4
    duration: 8
    family: FAMILY
objectives:
  - minimize: cot
constraints:
  fall_rate: {max: 0.05}
  steps_walked: {min: 20}
"""


def _spec(tmp_path, family="{episodes: 6, max_steps: 40, seed: 3, model_error: 0.1, early_stop: true}",
          text=_STUDY):
    path = tmp_path / "s.yaml"
    path.write_text(text.replace("FAMILY", family))
    return load_study_spec(path)


@dataclass
class _Counting:
    """A walker that counts the episodes it walks and records their draws."""

    inner: BernoulliWalker
    seen: list

    def __call__(self, episode: Episode) -> EpisodeResult:
        self.seen.append((episode.index, episode.terrain_seed, episode.noise_seed, episode.model_seed))
        return self.inner(episode)


def _rows(n: int = 1):
    return [{"survival": 1.0, "walked": True}] * n


def test_a_family_is_read_from_the_study_file_and_is_part_of_its_identity(tmp_path):
    spec = _spec(tmp_path)
    sc = spec.scenarios[1]
    assert sc.family == Family(episodes=6, max_steps=40, seed=3, model_error=0.1, early_stop=True)
    assert spec.identity()["scenarios"][1]["family"] == {"episodes": 6, "max_steps": 40, "seed": 3,
                                                         "model_error": 0.1, "early_stop": True}
    assert Family.from_dict(sc.family.to_dict()) == sc.family
    assert set(spec.on_demand_scores) == {"fall_rate", "steps_walked"}
    assert spec.family_options == {"fall_rate_max": 0.05, "steps_walked_min": 20.0}
    # a study without a family keeps its identity: no "family" key in its scenarios
    assert "family" not in spec.identity()["scenarios"][0]


@pytest.mark.parametrize("family, needle", [
    ("{episodes: 0, max_steps: 40}", "scenarios.1.family.episodes"),
    ("{episodes: 4}", "max_steps"),
    ("{episodes: 4, max_steps: 40, seeds: 1}", "seeds"),
    ("{episodes: 4, max_steps: 40, model_error: -1}", "model_error"),
    ("{episodes: 4, max_steps: 40, early_stop: maybe}", "early_stop"),
    ("{episodes: 4, max_steps: 40, push: {force: 100, window: [5, 2]}}", "window"),
    ("{episodes: 4, max_steps: 40, terrain: 'bumpy'}", "terrain"),
    ("7", "family"),
])
def test_a_bad_family_is_one_line_naming_the_field(tmp_path, family, needle):
    with pytest.raises(ConfigError) as err:
        _spec(tmp_path, family)
    text = str(err.value)
    assert needle in text and "s.yaml" in text and "\n" not in text


def test_fall_rate_needs_a_family(tmp_path):
    text = _STUDY.replace("    family: FAMILY\n", "    name: second\n")
    with pytest.raises(ConfigError, match="needs a scenario with a family"):
        _spec(tmp_path, text=text)


def test_every_trial_meets_the_same_draws():
    """Common random numbers: two gain sets (two trials) get the same episodes' seeds, so the same
    Bernoulli walker scores them the same; another family seed draws other episodes."""
    fam = Family(episodes=12, max_steps=60, seed=4, model_error=0.1, push_force=100.0, push_window=(2.0, 6.0))
    sc = Scenario("fig4", 8.0, family=fam)
    a, b = _Counting(BernoulliWalker(0.02), []), _Counting(BernoulliWalker(0.02), [])
    sa = family_scores("gains A", [sc], _rows(), actuation="joints", walker=a)
    sb = family_scores("gains B", [sc], _rows(), actuation="joints", walker=b)
    assert a.seen == b.seen and sa == sb
    eps_a = fam.episodes_of("gains A", initial="fig4", actuation="joints")
    eps_b = fam.episodes_of("gains B", initial="fig4", actuation="joints")
    assert [e.pushes for e in eps_a] == [e.pushes for e in eps_b]
    assert all(2.0 <= e.pushes[0].t_start <= 6.0 for e in eps_a) and len({e.pushes for e in eps_a}) == 12
    other = Scenario("fig4", 8.0, family=Family(episodes=12, max_steps=60, seed=5))
    c = _Counting(BernoulliWalker(0.02), [])
    family_scores("gains A", [other], _rows(), actuation="joints", walker=c)
    assert {s[1:] for s in c.seen}.isdisjoint({s[1:] for s in a.seen})


def test_the_scores_are_the_pooled_rate_and_the_mean_steps():
    fam = Family(episodes=30, max_steps=50, seed=2)
    walker = BernoulliWalker(0.03)
    got = family_scores(None, [Scenario("fig4", 8.0, family=fam)], _rows(), actuation="joints", walker=walker)
    results = [walker(e) for e in fam.episodes_of(None, initial="fig4", actuation="joints")]
    falls, steps = sum(r.fell for r in results), sum(r.steps for r in results)
    assert 0 < falls < 30
    assert got == {"fall_rate": falls / (steps + falls), "steps_walked": steps / 30}


def test_early_stop_ends_a_hopeless_trial_and_keeps_it_infeasible():
    """p = 0.3 against fall_rate max 0.01: the bound is out of reach after a few falls; the stopped
    score still violates it, as the full run's does; steps_walked min likewise."""
    fam = dict(episodes=40, max_steps=50, seed=2)
    for bound in ({"fall_rate_max": 0.01}, {"steps_walked_min": 45.0}):
        full_w, stop_w = _Counting(BernoulliWalker(0.3), []), _Counting(BernoulliWalker(0.3), [])
        full = family_scores(None, [Scenario("fig4", 8.0, family=Family(**fam))], _rows(), actuation="joints",
                             walker=full_w, **bound)
        stopped = family_scores(None, [Scenario("fig4", 8.0, family=Family(**fam, early_stop=True))], _rows(),
                                actuation="joints", walker=stop_w, **bound)
        assert len(full_w.seen) == 40 and len(stop_w.seen) < 20  # rate: after 14 falls, 14 / (3 x 14 + 26 x 50) > 0.01
        assert stop_w.seen == full_w.seen[:len(stop_w.seen)]
        if "fall_rate_max" in bound:
            assert full["fall_rate"] > 0.01 and stopped["fall_rate"] >= full["fall_rate"]
        else:
            assert full["steps_walked"] < 45 and stopped["steps_walked"] <= full["steps_walked"]


def test_early_stop_runs_every_episode_of_a_feasible_trial():
    fam = Family(episodes=20, max_steps=50, seed=2, early_stop=True)
    w = _Counting(BernoulliWalker(0.0005), [])
    got = family_scores(None, [Scenario("fig4", 8.0, family=fam)], _rows(), actuation="joints", walker=w,
                        fall_rate_max=0.05, steps_walked_min=20.0)
    assert len(w.seen) == 20 and got["fall_rate"] <= 0.05


def test_a_study_trial_records_the_family_scores_on_the_fake_rollout(tmp_path):
    spec = _spec(tmp_path)
    ev = evaluate_params(spec, {"k_d2@1": 831.0}, rollout=fake_rollout)
    assert ev.fall_rate is not None and ev.steps_walked is not None
    assert {"fall_rate", "steps_walked"} <= set(ev.scores())
    constraint = {c.name: c.value(ev) for c in spec.constraints}
    assert constraint["fall_rate.max"] == pytest.approx(ev.fall_rate - 0.05)


def test_a_family_on_the_real_simulator():
    """Two episodes of the library's 0.81 m/s gait, 25 steps each, on flat ground with the exact model:
    both reach K (the gait walks 100 steps from fig4, tests/test_robustness_cli.py)."""
    import walktune
    from walktune.config import resolve_gains_path

    gains = walktune.Gains.from_yaml(resolve_gains_path("v0.81"))
    sc = Scenario("fig4", 6.0, family=Family(episodes=2, max_steps=25, seed=0))
    ev = evaluate(gains, [sc], scores=["fall_rate", "steps_walked"])
    assert ev.fall_rate == 0.0 and ev.steps_walked == 25.0
    assert ev.scenarios[0]["walked"]


@pytest.mark.parametrize("terrain, says", [
    ("rough:sigma=-0.01,corr=0.2", "sigma = -0.01: expected a number >= 0 (m)"),
    ("rough:sigma=0.01,corr=0.2,seed=5", "seed=5: leave the seed out: each episode draws its own terrain"),
])
def test_a_bad_family_terrain_names_the_spec_as_written(tmp_path, terrain, says):
    """Each episode draws its own seed= (`walktune.robustness.episodes`): the refusal names the spec the
    file gives and what is wrong with it (a seed of its own, which no episode would use, included), never
    the seeded spec of a draw the file does not contain."""
    with pytest.raises(ConfigError) as err:
        _spec(tmp_path, f"{{episodes: 4, max_steps: 40, terrain: '{terrain}'}}")
    text = str(err.value)
    assert "scenarios.1.family.terrain" in text and repr(terrain) in text, text
    assert says in text, text
    assert "seed=0" not in text and text.count("rough:") == 1 and "\n" not in text, text
