"""The second round of the human_scale 0.81 m/s gait (studies/robot_v0.81_robust.yaml) is the study its header
and docs/robustness.md describe: warm-started from the packaged robot_v0.81 inside its search space, and its
rough-ground family walked under the study's robot profile (a family takes its own `robot:`; without it the
episodes run with no profile), on four times the first round's steps, drawn from its own seed."""
from __future__ import annotations

import numpy as np

from walktune.config import resolve_gains_path, resolve_study_path
from walktune.robot import load_robot
from walktune.tuning.spec import load_study_spec


def _spec():
    return load_study_spec(resolve_study_path("robot_v0.81_robust"))


def test_it_starts_from_robot_v081_inside_its_space():
    spec = _spec()
    assert spec.base_gains_path == str(resolve_gains_path("robot_v0.81"))
    for p in spec.space.parameters:
        value = spec.base_gains.get(p.name)
        assert p.low < value < p.high, (p.name, value)
    unit = spec.space.to_unit({p.name: spec.base_gains.get(p.name) for p in spec.space.parameters})
    assert np.all((unit > 0) & (unit < 1))


def test_its_family_walks_under_the_studys_profile_on_its_own_draws():
    spec = _spec()
    first = load_study_spec(resolve_study_path("robot_v0.81"))
    (family_sc,) = [s for s in spec.scenarios if s.family is not None]
    (first_sc,) = [s for s in first.scenarios if s.family is not None]
    assert load_robot(family_sc.family.robot) == spec.robot == load_robot("human_scale")
    episodes = family_sc.family.episodes_of(spec.base_gains, initial=family_sc.initial, actuation=spec.actuation)
    assert {load_robot(ep.robot) for ep in episodes} == {spec.robot}
    assert len(episodes) * family_sc.family.max_steps >= 4 * first_sc.family.episodes * first_sc.family.max_steps
    assert family_sc.family.seed != first_sc.family.seed
    assert family_sc.family.terrain == first_sc.family.terrain == "rough:sigma=0.01,corr=0.2"
