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


@pytest.mark.parametrize("mfpt_terrain", [ROUGH, "flat"])
def test_a_library_under_a_sampled_robot_is_refused(sampled, tmp_path, mfpt_terrain):
    """Every candidate of a library meets its model-error check (verify.model_error: Fig. 12's draws), which a
    sampled controller cannot run: the library is refused when it is read, not at its first verification."""
    data = {
        "name": "roblib", "base_gains": "table2", "actuation": "joints", "robot": str(sampled), "seed": 5,
        "speeds": [0.7], "speed_tol": 0.05, "trials_per_speed": 2, "work_dir": str(tmp_path / "work"),
        "out_dir": str(tmp_path / "speeds"), "sampler": {"name": "random"},
        "space": {"th_b": {"low": 87.3, "high": 87.7}}, "scenarios": [{"initial": "fig5", "duration": 6}],
        "objectives": [{"minimize": "cot"}], "constraints": {"survival_time": {"min": 1.0}},
        "verify": {"candidates": 1, "mfpt": {"episodes": 2, "max_steps": 4, "terrain": mfpt_terrain,
                                             "initial": "fig5"}},
    }
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    with pytest.raises(ConfigError) as err:
        load_library_spec(path)
    text = str(err.value)
    assert text.startswith(f"{path}: robot = ") and ": verify.model_error: a sampled controller" in text, text
    assert "\n" not in text
    data["robot"] = str(HUMAN)  # the same library under the continuous profile loads
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert load_library_spec(path).robot.name == "human_scale"


@pytest.mark.parametrize("family, where", [
    ("{episodes: 2, max_steps: 5, model_error: 0.1}", "scenarios.0.family.model_error"),
])
def test_a_study_refuses_model_error_draws_under_a_sampled_robot(sampled, tmp_path, family, where):
    path = tmp_path / "s.yaml"
    path.write_text(_STUDY + f"robot: {sampled.name}\nscenarios: [{{initial: fig5, family: {family}}}]\n")
    with pytest.raises(ConfigError) as err:
        load_study_spec(path)
    assert str(err.value).startswith(f"{path}: {where} = 0.1: robot = 'sampled.yaml': a sampled controller"), err.value
    own = tmp_path / "own.yaml"
    own.write_text(_STUDY + f"scenarios: [{{initial: fig5, family: {{episodes: 2, max_steps: 5, model_error: 0.1,"
                   f" robot: {sampled}}}}}]\n")
    with pytest.raises(ConfigError, match=r"scenarios\.0\.family\.model_error = 0\.1: robot = .*a sampled controller"):
        load_study_spec(own)
    screen = tmp_path / "screen.yaml"
    screen.write_text(_STUDY.replace("objectives: [{minimize: cot}]", "objectives: [{minimize: cot}]\n"
                                     "constraints: {model_error: {min: 0.9}}")
                      + f"robot: {sampled.name}\nscenarios: [{{initial: fig5}}]\n")
    with pytest.raises(ConfigError, match=r"robot = 'sampled\.yaml': the model_error screen: a sampled controller"):
        load_study_spec(screen)


@pytest.mark.parametrize("argv", [
    ["uncertainty", "--trials", "2"],
    ["robustness", "--model-error", "0.1", "--episodes", "1", "--max-steps", "2"],
])
def test_the_commands_refuse_model_error_draws_under_a_sampled_robot(sampled, capsys, argv):
    assert main(argv + ["--gains", "v0.81", "--robot", str(sampled)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == ("walktune: error: --robot sampled: a sampled controller (or noisy sensors) with a wrong controller"
                   " model (a model-error draw) is not simulated: use a profile without sampling, or no model error"), err


@pytest.mark.parametrize("argv", [
    ["compare", "v0.81", "--scenarios", "fig4", "--terrain", "steps:0.01@2"],
    ["push", "--gains", "v0.81", "--terrain", "ramp:2", "--at", "4", "--sim-duration", "10", "--window", "4"],
    ["sweep", "--gains", "v0.81", "--terrain", ROUGH + ",seed=1", "--grid", "k_d2@1=700:800:100"],
])
def test_the_experiments_refuse_a_sampled_robot_on_a_profile_before_any_run(sampled, capsys, argv):
    assert main(argv + ["--robot", str(sampled)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("walktune: error: --robot sampled --terrain ") and "a sampled controller (or noisy" in err, err
    assert "\n" not in err and "raised" not in err
