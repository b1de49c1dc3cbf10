"""The packaged gait tuned for the human_scale robot profile (gains/speeds_robot, `--gains robot_v0.81`) walks
under that profile as its file and its study claim: from the study's flat starts, at the study's target speed
within its tolerance, no dearer than the study's cost bound, within the profile's torque limits; and
`walktune export`'s verdict runs under the study's profile."""
from __future__ import annotations

import numpy as np
import pytest

import walktune as wt
from walktune.config import data_file, resolve_gains_path, resolve_study_path
from walktune.config.paths import ROBOT_GAINS
from walktune.robot import load_robot
from walktune.tuning.spec import load_study_spec

NAME = "robot_v0.81"


@pytest.fixture(scope="module")
def packaged():
    """(gains, provenance, the study spec its provenance names)."""
    path = resolve_gains_path(NAME)
    assert path == data_file("gains", ROBOT_GAINS, "v0.81.yaml")
    gains, provenance = wt.Gains.load_with_provenance(path)
    spec = load_study_spec(resolve_study_path(provenance["study"]))
    return gains, provenance, spec


def test_the_study_is_the_one_that_made_it(packaged):
    _, provenance, spec = packaged
    assert spec.name == provenance["study"] == "robot_v0.81"
    # tuned under today's packaged human_scale, figure for figure (the profile was not bent to the gait)
    assert spec.robot == load_robot("human_scale")
    assert provenance["robot"] == load_robot("human_scale").to_dict()
    assert provenance["feasible"] is True


def test_it_walks_under_the_profile_from_the_studys_flat_starts(biped, packaged):
    """10 s from each of the study's flat starts (fig4, fig5) under human_scale: walking, the mean |v - target|
    within the study's tolerance and the mean cot_positive within its bound (the study's constraints), and no
    joint torque above the profile's peak."""
    gains, _, spec = packaged
    robot = load_robot("human_scale")
    tol = next(c.bound for c in spec.constraints if c.name == "target_speed")
    cot_max = next(c.bound for c in spec.constraints if c.name == "cot.max")
    starts = sorted({s.initial for s in spec.scenarios if s.family is None})
    assert starts == ["fig4", "fig5"]
    peaks = np.array([robot.actuators.hip.peak_torque, robot.actuators.knee.peak_torque,
                      robot.actuators.ankle.peak_torque] * 2)
    speeds, cots = [], []
    for start in starts:
        result = wt.simulate(biped, gains, wt.initial_state(start), duration=10.0, robot=robot)
        m = result.metrics
        assert m.status == "walking", (start, m.reason)
        assert np.all(np.abs(result.u) <= peaks * (1 + 1e-9))
        assert m.cot_total > m.cot_positive  # copper losses and joint friction cost on top
        speeds.append(m.speed)
        cots.append(m.cot_positive)
    assert np.mean([abs(v - spec.target_speed) for v in speeds]) <= tol
    assert np.mean(cots) <= cot_max


def test_the_export_verdict_runs_under_the_study_robot(biped):
    """`walktune export`'s verdict walks the set under the study's profile: v0.81 walks in the paper's world
    and falls from fig4 under human_scale exactly where `simulate` under that profile falls."""
    from walktune.tuning.verdict import export_verdict, format_verdict

    gains = wt.Gains.from_yaml(resolve_gains_path("v0.81"))
    robot = load_robot("human_scale")
    paper = export_verdict(gains, actuation="joints")
    on_robot = export_verdict(gains, actuation="joints", robot=robot)
    assert paper.walked == ("fig4", "fig5", "fig6") and paper.robot is None
    alone = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=10.0, robot=robot)
    assert alone.metrics.status != "walking"
    assert on_robot.ended["fig4"] == (str(alone.metrics.status), pytest.approx(alone.t[-1], abs=1e-9))
    assert on_robot.robot == "human_scale" and "under robot human_scale" in format_verdict(on_robot)


def test_robustness_names_the_gait_as_given(capsys):
    """`walktune robustness --gains robot_v0.81` reports the gait as robot_v0.81 (its file is
    speeds_robot/v0.81.yaml, whose stem is the speed library entry's name), from the profile's walking start."""
    import json

    from walktune.cli import main

    assert main(["robustness", "--gains", NAME, "--robot", "human_scale", "--terrain", "rough:sigma=0.01,corr=0.2",
                 "--episodes", "1", "--max-steps", "2", "--seed", "1", "--json", "--no-progress"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["gains"] == NAME
