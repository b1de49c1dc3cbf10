"""The third round of the human_scale 0.81 m/s gait (studies/robot_v0.81_gsn.yaml) and its candidate
(docs/robustness/robot_v0.81_gsn_trial13.yaml) are what their headers and docs/robustness.md say: the study ranks gaits
by the gait sensitivity norm from the packaged robot_v0.81, inside its space, with a rough-ground screen on
draws of its own; the candidate is robot_v0.81 with its trial's parameters and nothing else, and walks under
the profile from fig4 and from fig5 (each, not only on average) inside the study's speed band and below
Table II's cost, within the profile's torque limits."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import walktune as wt
from walktune.config import resolve_gains_path, resolve_study_path
from walktune.robot import load_robot
from walktune.tuning.spec import load_study_spec

CANDIDATE = Path(__file__).resolve().parents[1] / "docs" / "robustness" / "robot_v0.81_gsn_trial13.yaml"
#: the seeds the earlier rounds' families drew (studies/robot_v0.81.yaml, robot_v0.81_robust.yaml) and the
#: seeds of the measurements on unseen draws (docs/robustness.md)
_OTHER_SEEDS = {0, 11, 7, 9}


@pytest.fixture(scope="module")
def spec():
    return load_study_spec(resolve_study_path("robot_v0.81_gsn"))


def test_it_ranks_by_gsn_from_robot_v081_inside_its_space(spec):
    assert [(o.metric, o.direction) for o in spec.objectives] == [("gsn", "minimize")]
    assert spec.base_gains_path == str(resolve_gains_path("robot_v0.81"))
    for p in spec.space.parameters:
        value = spec.base_gains.get(p.name)
        assert p.low < value < p.high, (p.name, value)
    (family_sc,) = [s for s in spec.scenarios if s.family is not None]
    assert load_robot(family_sc.family.robot) == spec.robot == load_robot("human_scale")
    assert family_sc.family.seed not in _OTHER_SEEDS
    assert family_sc.family.terrain == "rough:sigma=0.01,corr=0.2"


def test_the_candidate_is_robot_v081_with_its_trials_parameters(spec):
    gains, provenance = wt.Gains.load_with_provenance(CANDIDATE)
    assert provenance["study"] == spec.name and provenance["feasible"] is True
    params = provenance["params"]
    assert set(params) == set(spec.space.names)
    unit = spec.space.to_unit(params)
    assert np.all((unit > 0) & (unit < 1))
    rebuilt = spec.base_gains.with_values(params)
    assert rebuilt == gains


def test_the_candidate_walks_from_fig4_and_fig5_under_the_profile(biped, spec):
    gains = wt.Gains.from_yaml(CANDIDATE)
    robot = load_robot("human_scale")
    tol = next(c.bound for c in spec.constraints if c.name == "target_speed")
    cot_max = next(c.bound for c in spec.constraints if c.name == "cot.max")
    peaks = np.array([robot.actuators.hip.peak_torque, robot.actuators.knee.peak_torque,
                      robot.actuators.ankle.peak_torque] * 2)
    for start in ("fig4", "fig5"):
        result = wt.simulate(biped, gains, wt.initial_state(start), duration=10.0, robot=robot)
        m = result.metrics
        assert m.status == "walking", (start, m.reason)
        assert abs(m.speed - spec.target_speed) <= tol, (start, m.speed)
        assert m.cot_positive < cot_max, (start, m.cot_positive)
        assert np.all(np.abs(result.u) <= peaks * (1 + 1e-9))
