"""A sampled controller (or noisy sensors) walks only the ground line: on a profiled ground (ramp, steps,
rough) the rollout refuses it (`walktune.sim.rollout`). Every place that takes both a robot profile and a
terrain says so before anything runs, in one line naming the field (exit 2 from the CLI), instead of
failing each rollout, trial or episode later."""
from __future__ import annotations

import pytest
import yaml

import walktune as wt
from walktune.cli import main
from walktune.errors import ConfigError
from walktune.library.spec import load_library_spec
from walktune.tuning.spec import load_study_spec

HUMAN = wt.config.paths.repo_configs_dir() / "robots" / "human_scale.yaml"
ROUGH = "rough:sigma=0.01,corr=0.2"
_STUDY = ("name: t\nbase_gains: tuned_efficient\nn_trials: 1\nspace: {k_d2@1: {low: 740, high: 920}}\n"
          "objectives: [{minimize: cot}]\n")


@pytest.fixture
def sampled(tmp_path):
    """human_scale with its controller sampled at 1 kHz."""
    text = HUMAN.read_text().replace("name: human_scale", "name: sampled")
    assert "  rate: null" in text
    path = tmp_path / "sampled.yaml"
    path.write_text(text.replace("  rate: null", "  rate: 1000", 1))
    assert wt.robot.load_robot(path).sampled
    return path


@pytest.mark.parametrize("terrain", [ROUGH, "steps:0.01@2"])
def test_the_robustness_command_refuses_it_before_any_episode(sampled, tmp_path, capsys, terrain):
    out = tmp_path / "o"
    argv = ["robustness", "--gains", "robot_v0.81", "--robot", str(sampled), "--terrain", terrain,
            "--episodes", "1", "--max-steps", "3", "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"walktune: error: --robot {str(sampled)!r}: a sampled controller (or noisy sensors) on"
                          f" terrain {terrain!r} is not simulated yet") and "\n" not in err, err
    assert "raised" not in err and not out.exists()


def test_the_robustness_command_takes_it_on_flat_ground_and_slopes():
    from walktune.robustness.episodes import episode_problem

    assert episode_problem(terrain="flat", robot=str(HUMAN)) is None
    assert episode_problem(terrain="slope:3", robot=str(HUMAN)) is None


@pytest.mark.parametrize("scenario, where", [
    (f"{{initial: fig4, terrain: '{ROUGH},seed=1'}}", "scenarios.1.terrain"),
    ("{initial: fig4, terrain: 'ramp:2'}", "scenarios.1.terrain"),
    (f"{{initial: fig4, family: {{episodes: 2, max_steps: 5, terrain: '{ROUGH}'}}}}", "scenarios.1.family.terrain"),
])
def test_a_study_refuses_it_where_the_study_robot_walks_a_profile(sampled, tmp_path, scenario, where):
    path = tmp_path / "s.yaml"
    path.write_text(_STUDY + f"robot: {sampled.name}\nscenarios: [{{initial: fig5}}, {scenario}]\n")
    with pytest.raises(ConfigError) as err:
        load_study_spec(path)
    text = str(err.value)
    assert text.startswith(f"{path}: {where} = ") and "robot = 'sampled.yaml': a sampled controller" in text, text
    assert "\n" not in text


def test_a_study_family_with_a_sampled_robot_of_its_own_is_refused(sampled, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(_STUDY + "scenarios: [{initial: fig5, family: {episodes: 2, max_steps: 5, terrain: '"
                    + ROUGH + f"', robot: {sampled}}}}}]\n")
    with pytest.raises(ConfigError) as err:
        load_study_spec(path)
    text = str(err.value)
    assert "scenarios.0.family.robot" in text and "a sampled controller (or noisy sensors) on terrain" in text, text


def test_a_library_refuses_its_mfpt_check_on_a_profile_under_a_sampled_robot(sampled, tmp_path):
    data = {
        "name": "roblib", "base_gains": "table2", "actuation": "joints", "robot": str(sampled), "seed": 5,
        "speeds": [0.7], "speed_tol": 0.05, "trials_per_speed": 2, "work_dir": str(tmp_path / "work"),
        "out_dir": str(tmp_path / "speeds"), "sampler": {"name": "random"},
        "space": {"th_b": {"low": 87.3, "high": 87.7}}, "scenarios": [{"initial": "fig5", "duration": 6}],
        "objectives": [{"minimize": "cot"}], "constraints": {"survival_time": {"min": 1.0}},
        "verify": {"candidates": 1, "mfpt": {"episodes": 2, "max_steps": 4, "terrain": ROUGH, "initial": "fig5"}},
    }
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigError) as err:
        load_library_spec(path)
    text = str(err.value)
    assert text.startswith(f"{path}: verify.mfpt.terrain = {ROUGH!r}: robot = ") and "sampled controller" in text, text
    data["verify"]["mfpt"]["terrain"] = "flat"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert load_library_spec(path).mfpt.terrain == "flat"
