"""The actuators' margin scores of a study (peak_torque, saturated): real rollouts against the rollouts' own
metrics, the paper's world without limits, the study file's names, and the stored order of the scores."""
from __future__ import annotations

import math

import pytest

import walktune
from walktune.config.paths import repo_configs_dir
from walktune.controller.gains import Gains
from walktune.errors import ConfigError
from walktune.robot import load_robot
from walktune.tuning import evaluate as ev
from walktune.tuning.spec import load_study_spec
from walktune.tuning.study_runtime.trial import penalized_values

STUDY = """
name: margin
base_gains: {base}
n_trials: 1
space: {{k_d2@1: {{low: 600, high: 800}}}}
scenarios: [{{initial: fig4, duration: 3}}]
objectives: [{{minimize: cot}}]
{constraints}
"""


def _spec(tmp_path, constraints=""):
    p = tmp_path / "s.yaml"
    p.write_text(STUDY.format(base=repo_configs_dir() / "gains" / "tuned_efficient.yaml", constraints=constraints))
    return load_study_spec(p)


def _by_hand(gains, scenarios, biped):
    """(peak_torque, saturated) from `walktune.simulate`'s metrics of each scenario, condensed here."""
    peaks, fractions, rows = [], [], []
    for sc in scenarios:
        res = ev.simulate_rollout(biped, gains, sc, "joints")
        walked = res.status == "walking"
        rows.append(walked)
        if walked:
            peaks.append(res.metrics["peak_torque"])
            fractions.append(max(res.metrics["saturated_fraction"]))
        else:
            fractions.append(1.0)
    return (max(peaks) if peaks else None), sum(fractions) / len(fractions), rows


@pytest.mark.parametrize("robot, gains, starts", [
    ("human_scale", "speeds_robot/v0.81.yaml", ("fig4", "fig6")),   # walks from fig4, falls from fig6
    (None, "tuned_efficient.yaml", ("fig4", "fig5")),              # the paper's world: walks from both
])
def test_margin_scores_are_the_rollouts_max_and_mean(robot, gains, starts):
    biped = walktune.Biped.default()
    g = Gains.from_yaml(repo_configs_dir() / "gains" / gains)
    profile = load_robot(robot) if robot else None
    scenarios = [ev.Scenario(s, duration=3.0, robot=profile) for s in starts]
    e = ev.evaluate(g, scenarios, biped=biped, scores=ev.MARGIN_SCORES)
    peak, saturated, walked = _by_hand(g, scenarios, biped)
    assert [r["walked"] for r in e.scenarios] == walked
    assert e.peak_torque == peak and e.saturated == saturated
    assert set(e.scores()) >= {"peak_torque", "saturated"}
    if robot is None:  # no torque limits: nothing saturates
        assert walked == [True, True] and e.saturated == 0.0
    else:  # a walk at the profile's limits, and a fall that counts as saturated throughout
        assert walked == [True, False] and 0.5 < e.saturated < 1.0


def test_margin_scores_only_when_asked():
    """A study that names neither keeps its stored scores as they were (`export --check` of old trials)."""
    gains = Gains.from_yaml(repo_configs_dir() / "gains" / "tuned_efficient.yaml")
    e = ev.evaluate(gains, [ev.Scenario("fig4", duration=3.0)])
    assert e.peak_torque is None and e.saturated is None
    assert "peak_torque" not in e.scores() and "saturated" not in e.scores()
    # the new names come after every stored one, so the scores' order of old studies is unchanged
    assert ev.SCORE_NAMES[-2:] == ("peak_torque", "saturated")


def test_margin_scores_of_rows_that_did_not_walk():
    """The penalties, from rows written here (an independent small case)."""
    rows = [{"walked": True, "survival": 1.0, "peak_torque": 90.0},
            {"walked": False, "survival": 0.45, "peak_torque": 500.0},   # a fall's peak does not count
            {"walked": True, "survival": 1.0, "peak_torque": 113.0}]
    out = ev.margin_scores(rows, [(0.0, 0.1, 0.0, 0.05, 0.0, 0.0), (1.0,) * 6, (0.0,) * 5 + (math.nan,)])
    assert out == {"peak_torque": 113.0, "saturated": (0.1 + 1.0 + 1.0) / 3}
    fell = [{"walked": False, "survival": 0.45, "peak_torque": 500.0}]
    assert ev.margin_scores(fell, [None]) == {"peak_torque": ev.PEAK_TORQUE_PENALTY * 1.55, "saturated": 1.0}


def test_a_study_constrains_saturated_and_a_typo_is_one_line(tmp_path):
    spec = _spec(tmp_path, "constraints: {saturated: {max: 0.0}, peak_torque: {max: 101.7}}")
    assert [(c.name, c.metric, c.kind, c.bound) for c in spec.constraints] == [
        ("saturated.max", "saturated", "max", 0.0), ("peak_torque.max", "peak_torque", "max", 101.7)]
    assert spec.on_demand_scores == ("peak_torque", "saturated")
    e = ev.evaluate(spec.base_gains, spec.scenarios, scores=spec.on_demand_scores)
    _, constraints, _ = penalized_values(spec, e)
    assert constraints == {"saturated.max": e.saturated, "peak_torque.max": e.peak_torque - 101.7}
    with pytest.raises(ConfigError) as err:
        _spec(tmp_path, "constraints: {saturation: {max: 0.0}}")
    msg = str(err.value)
    assert "\n" not in msg and "s.yaml" in msg and "saturation" in msg and "did you mean saturated?" in msg
