"""The fourth round of the human_scale 0.81 m/s gait (studies/robot_v0.81_fig6.yaml) is what its header and
docs/robustness.md say: from the packaged robot_v0.81, inside its space, on the three starts fig4, fig5 and
fig6 and the three pushes robot_v0.81 does not recover (the paper's +-200 N for 0.2 s), under the profile."""
from __future__ import annotations

from walktune.config import resolve_gains_path, resolve_study_path
from walktune.experiments.pushes import PAPER_PUSH_TIMES, PUSH_DURATION, PUSH_FORCE
from walktune.robot import load_robot
from walktune.tuning.spec import load_study_spec


def test_it_starts_from_robot_v081_inside_its_space_on_the_three_starts_and_pushes():
    spec = load_study_spec(resolve_study_path("robot_v0.81_fig6"))
    assert spec.base_gains_path == str(resolve_gains_path("robot_v0.81"))
    assert spec.robot == load_robot("human_scale")
    for p in spec.space.parameters:
        value = spec.base_gains.get(p.name)
        assert p.low < value < p.high, (p.name, value)
    assert all(s.family is None and s.duration == 10.0 for s in spec.scenarios)
    unpushed = [s.initial for s in spec.scenarios if not s.pushes]
    assert unpushed == ["fig4", "fig5", "fig6"]
    pushed = {(s.initial, p.t_start, p.duration, p.fx) for s in spec.scenarios for p in s.pushes}
    assert pushed == {("fig4", PAPER_PUSH_TIMES["normal"], PUSH_DURATION, PUSH_FORCE),
                      ("fig6", PAPER_PUSH_TIMES["slow"], PUSH_DURATION, PUSH_FORCE),
                      ("fig6", PAPER_PUSH_TIMES["slow"], PUSH_DURATION, -PUSH_FORCE)}
    assert {c.name for c in spec.constraints} == {"target_speed", "survival_time.min"}
    assert spec.target_speed == 0.81
