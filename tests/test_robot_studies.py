"""`robot:` in study files: the profile reaches every scenario, the stored identity, the exported provenance."""
from __future__ import annotations

import pytest
import yaml

from walktune.errors import ConfigError
from walktune.robot import load_robot
from walktune.testing.fake import fake_rollout

_STUDY = ("name: robotic\nbase_gains: table2\nn_trials: 2\nsampler: random\nstorage: {log}\n{robot}"
          "space: {{th_b: {{low: 80, high: 90}}}}\nscenarios: [{{initial: fig4, duration: 10}}]\n"
          "objectives: [{{minimize: cot}}]\n")


def _study(tmp_path, robot_line: str):
    path = tmp_path / "s.yaml"
    path.write_text(_STUDY.format(log=tmp_path / "s.log", robot=robot_line))
    return path


def test_study_robot_reaches_scenarios_identity_and_provenance(tmp_path):
    from walktune.controller.gains import Gains
    from walktune.tuning.results import export_trial, load_study, study_scenarios
    from walktune.tuning.spec import load_study_spec
    from walktune.tuning.study import run_study

    spec = load_study_spec(_study(tmp_path, "robot: human_scale\n"))
    human = load_robot("human_scale")
    assert spec.robot.actuators == human.actuators
    assert all(s.robot is spec.robot for s in spec.scenarios)
    assert spec.identity()["robot"]["actuators"]["ankle"]["peak_torque"] == 180
    seen = []

    def recording(biped, gains, scenario, actuation):
        seen.append(scenario.robot)
        return fake_rollout(biped, gains, scenario, actuation)

    run_study(spec, progress=False, rollout=recording)
    assert len(seen) == 2 and all(r.actuators == human.actuators for r in seen)
    study = load_study("robotic", spec.storage)
    assert study_scenarios(study)[0].robot.actuators == human.actuators
    out = tmp_path / "t.yaml"
    provenance = export_trial(study, study.trials[0], out, rollout=recording)
    assert provenance["robot"]["name"] == "human_scale"
    assert Gains.from_yaml(out) is not None  # the file with its provenance still loads
    assert "human_scale" in out.read_text()


def test_study_without_robot_keeps_its_identity(tmp_path):
    from walktune.tuning.spec import load_study_spec

    assert "robot" not in load_study_spec(_study(tmp_path, "")).identity()
    assert "robot" not in load_study_spec(_study(tmp_path, "robot: paper\n")).identity()


_FAMILY_STUDY = ("name: robotic\nbase_gains: table2\nn_trials: 2\nsampler: random\nstorage: {log}\n{robot}"
                 "space: {{th_b: {{low: 80, high: 90}}}}\nscenarios:\n"
                 "  - {{initial: fig4, duration: 10}}\n"
                 "  - {{initial: fig4, duration: 10, family: {{episodes: 2, max_steps: 5, terrain: flat}}}}\n"
                 "  - {{initial: fig4, duration: 10, name: own, family: {{episodes: 2, max_steps: 5, robot: paper}}}}\n"
                 "objectives: [{{minimize: cot}}]\n")


def test_a_family_without_its_own_robot_runs_on_the_studys(tmp_path):
    from walktune.tuning.spec import load_study_spec

    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "mine.yaml").write_text(yaml.safe_dump(load_robot("human_scale").to_dict()))
    for line, ref in (("robot: human_scale\n", "human_scale"),
                      ("robot: robots/mine.yaml\n", str((tmp_path / "robots" / "mine.yaml").resolve()))):
        path = tmp_path / "s.yaml"
        path.write_text(_FAMILY_STUDY.format(log=tmp_path / "s.log", robot=line))
        spec = load_study_spec(path)
        families = [s.family for s in spec.scenarios]
        assert families[0] is None
        assert families[1].robot == ref  # it names none: the study's profile, as its episodes load it
        assert families[2].robot == "paper"  # its own is kept
        assert families[1].to_dict()["robot"] == ref  # and so in the stored identity
    path.write_text(_FAMILY_STUDY.format(log=tmp_path / "s.log", robot=""))
    assert load_study_spec(path).scenarios[1].family.robot is None  # no study robot: the paper's world


@pytest.mark.parametrize("line, needle", [
    ("robot: human_scal\n", "did you mean human_scale"),
    ("robot: human_scale\nactuation: ideal\n", "actuation = 'ideal'"),
    ("robot: 3\n", "robot = 3"),
])
def test_study_bad_robot_is_one_line(tmp_path, line, needle):
    from walktune.tuning.spec import load_study_spec

    path = _study(tmp_path, line)
    with pytest.raises(ConfigError) as info:
        load_study_spec(path)
    msg = str(info.value)
    assert msg.startswith(str(path)) and needle in msg and "\n" not in msg, msg


def test_library_robot_reaches_every_speeds_study(tmp_path):
    """A library file's robot: is the profile of each speed's study (its checks: tests/test_library_robot.py);
    its refine: is then refused in one line (`walktune optimize` cannot apply a profile)."""
    import yaml

    from walktune.config import data_file
    from walktune.library.spec import load_library_spec

    lib = data_file("studies", "speed_library.yaml")
    data = yaml.safe_load(lib.read_text())
    data.update(robot="human_scale", base_gains=str(lib.parent / data["base_gains"]))
    for value in data["per_speed"].values():
        if "base_gains" in value:
            value["base_gains"] = str(lib.parent / value["base_gains"])
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError) as info:
        load_library_spec(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: refine = ") and "not with robot 'human_scale'" in msg and "\n" not in msg, msg
    data["refine"] = False
    path.write_text(yaml.safe_dump(data))
    spec = load_library_spec(path)
    human = load_robot("human_scale")
    assert spec.robot == human
    assert all(sc.robot == human for sc in spec.study_spec(spec.first_speed, spec.template["base_gains"]).scenarios)
