"""Coulomb friction where a gait is judged: --friction on compare, push, sweep, uncertainty and robustness,
`friction:` in a study file's scenario, and a robot profile's friction_mu.

Each command's default is checked against the same command with --friction inf (the feet never slip: the
JSON must be identical), and a finite mu against a direct `walktune.simulate(..., friction=mu)` rollout of the
same gait: the command reports the slip (or the fall) that rollout has. Bad values are one line, exit 2.
"""
from __future__ import annotations

import json
import math

import pytest

import walktune as wt
from walktune.cli import main
from walktune.errors import ConfigError
from walktune.tuning.spec import load_study_spec

PAPER = wt.config.paths.repo_configs_dir() / "robots" / "paper.yaml"


@pytest.fixture(scope="module")
def biped():
    return wt.Biped.default()


def _gains(name: str):
    return wt.Gains.from_yaml(wt.config.resolve_gains_path(name))


def _rollout(biped, gains, initial: str = "fig4", **kwargs):
    """The commands' rollout: from the named state at rest, settled on the contact points it names."""
    contact = wt.config.load_initial_states()[initial].contact
    return wt.simulate(biped, gains, wt.initial_state(initial, biped), **({"touching": contact} if contact else {}),
                       **kwargs)


def _json(capsys, argv: list[str]) -> dict:
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def _without_wall(data):
    if isinstance(data, dict):
        return {k: _without_wall(v) for k, v in data.items() if "wall" not in k}
    if isinstance(data, list):
        return [_without_wall(v) for v in data]
    return data


def _profile(tmp_path, name: str, *edits: tuple[str, str]):
    """A copy of the packaged paper profile named `name`, with the (old, new) text edits."""
    text = PAPER.read_text().replace("name: paper", f"name: {name}")
    for old, new in edits:
        assert old in text
        text = text.replace(old, new)
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


# the default is the feet that never slip ----------------------------------------------------------------------
@pytest.mark.parametrize("argv", [
    ["compare", "tuned_efficient", "--scenarios", "fig4", "--duration", "3", "--json"],
    ["push", "--gains", "tuned_efficient", "--sim-duration", "6", "--at", "2", "--window", "3", "--workers", "1",
     "--json"],
    ["sweep", "--gains", "tuned_efficient", "--grid", "th_b=85,88", "--sim-duration", "3", "--workers", "1",
     "--json"],
    ["uncertainty", "--gains", "tuned_efficient", "--trials", "2", "--sim-duration", "3", "--workers", "1",
     "--json"],
], ids=["compare", "push", "sweep", "uncertainty"])
def test_the_default_is_the_no_slip_run(capsys, argv):
    """Without --friction every command gives exactly its --friction inf output, with no friction fields."""
    default = _json(capsys, argv)
    no_slip = _json(capsys, argv + ["--friction", "inf"])
    for scenario in no_slip.get("scenarios", []):  # compare names the coefficient it was given (no slip)
        assert scenario.pop("friction") == "inf"
    assert default == no_slip
    assert "friction" not in json.dumps(default) and "slip" not in json.dumps(default)


@pytest.mark.slow  # about 7 s: the episodes pin the optimized kernels, scipy.stats
def test_the_default_robustness_is_the_no_slip_run(capsys):
    argv = ["robustness", "--gains", "v0.81", "--episodes", "2", "--max-steps", "4", "--start", "rest", "--json",
            "--no-progress"]
    default = _json(capsys, argv)
    no_slip = _json(capsys, argv + ["--friction", "inf"])
    assert no_slip.pop("friction") is None  # inf, written as null
    assert _without_wall(default) == _without_wall(no_slip)


def test_compare_rows_equal_the_direct_no_slip_rollout(capsys, biped):
    data = _json(capsys, ["compare", "tuned_efficient", "--scenarios", "fig4", "--duration", "3", "--json"])
    row = data["gain_sets"][0]["scenarios"][0]
    res = _rollout(biped, _gains("tuned_efficient"), duration=3.0)
    assert row["speed"] == res.metrics.speed and row["steps"] == res.metrics.steps


# a finite mu reaches the rollout ----------------------------------------------------------------------------
def test_compare_with_friction_reports_the_slip_of_the_rollout(capsys, biped):
    """tuned_efficient at mu 0.4 slides about 0.1-0.3 m (docs/ground.md's table): compare reports the direct
    rollout's slip and friction ratio, and names the scenario's mu."""
    data = _json(capsys, ["compare", "tuned_efficient", "--scenarios", "fig4", "--duration", "3", "--json",
                          "--friction", "0.4"])
    row = data["gain_sets"][0]["scenarios"][0]
    res = _rollout(biped, _gains("tuned_efficient"), duration=3.0, friction=0.4)
    assert data["friction"] == 0.4 and data["scenarios"][0]["friction"] == 0.4 and row["name"] == "fig4/mu0.4"
    assert row["slip_distance"] == sum(res.metrics.slip_distance) > 0.05
    assert row["max_friction_ratio"] == pytest.approx(0.4, rel=1e-6)
    assert main(["compare", "tuned_efficient", "--scenarios", "fig4", "--duration", "3", "--friction", "0.4"]) == 0
    assert "slip, both feet (m)" in capsys.readouterr().out


def test_push_with_friction_reports_the_slip_of_both_runs(capsys, biped):
    data = _json(capsys, ["push", "--gains", "tuned_efficient", "--sim-duration", "6", "--at", "2", "--window", "3",
                          "--workers", "1", "--json", "--friction", "0.4"])
    res = _rollout(biped, _gains("tuned_efficient"), duration=6.0, friction=0.4)
    (run,) = data["runs"]
    assert data["friction"] == 0.4 and data["gait"].endswith("at mu 0.4")
    assert run["reference_slip_distance"] == pytest.approx(sum(res.metrics.slip_distance), rel=1e-12)
    assert run["reference_slip_distance"] > 0.05 and run["slip_distance"] > 0.05


def test_sweep_with_friction_runs_the_points_with_it(capsys, biped):
    data = _json(capsys, ["sweep", "--gains", "tuned_efficient", "--grid", "th_b=88", "--sim-duration", "3",
                          "--workers", "1", "--json", "--friction", "0.4"])
    gains = _gains("tuned_efficient").with_values({"th_b": 88.0}, source="test")
    res = _rollout(biped, gains, duration=3.0, friction=0.4)
    no_slip = _rollout(biped, gains, duration=3.0)
    assert data["friction"] == 0.4
    assert data["points"][0]["speed"] == res.metrics.speed != no_slip.metrics.speed


def test_uncertainty_and_robustness_with_friction_fall_where_the_rollout_falls(capsys, biped):
    """v0.70 walks from fig4 without slip but falls at mu 0.8 (docs/ground.md's table): the exact-model trial
    of uncertainty (sigma 0) and an episode from rest fall with it."""
    res = _rollout(biped, _gains("v0.70"), duration=4.0, friction=0.8)
    assert res.status != "walking"
    argv = ["uncertainty", "--gains", "v0.70", "--trials", "1", "--sigma", "0", "--sim-duration", "4",
            "--workers", "1", "--json"]
    assert _json(capsys, argv)["modes"]["joints"]["walked"] == 1
    slipping = _json(capsys, argv + ["--friction", "0.8"])
    assert slipping["friction"] == 0.8
    assert slipping["modes"]["joints"]["walked"] == 0 and slipping["modes"]["joints"]["nominal"] == res.status
    argv = ["robustness", "--gains", "v0.70", "--episodes", "1", "--max-steps", "4", "--start", "rest", "--json",
            "--no-progress"]
    assert _json(capsys, argv)["falls"] == 0
    slipping = _json(capsys, argv + ["--friction", "0.8"])
    assert slipping["falls"] == 1 and slipping["friction"] == 0.8


# bad values ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("command", [["compare", "table2"], ["push"], ["sweep", "--grid", "th_b=85"],
                                     ["uncertainty"], ["robustness"]], ids=lambda c: c[0])
@pytest.mark.parametrize("bad", ["0", "-1", "nan", "slippery"])
def test_a_bad_friction_is_one_line_and_exit_2(capsys, command, bad):
    assert main(command + [f"--friction={bad}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"friction = {bad}" in err[0]


def test_where_friction_cannot_apply_is_one_line_and_exit_2(capsys, tmp_path):
    sampled = _profile(tmp_path, "sampled", ("rate: null", "rate: 500"))
    for argv in (["push", "--robot", str(sampled), "--friction", "0.8"],
                 ["robustness", "--robot", str(sampled), "--friction", "0.8"],
                 ["compare", "table2", "--friction", "0.8", "--stability"]):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "friction" in err[0] and "Traceback" not in err[0], argv


# study files -----------------------------------------------------------------------------------------------
_STUDY = ("name: t\nbase_gains: tuned_efficient\nn_trials: 1\nspace: {k_d2@1: {low: 740, high: 920}}\n"
          "objectives: [{minimize: cot}]\n")


def test_a_study_scenario_takes_a_friction(tmp_path, biped):
    from walktune.tuning.evaluate import run_scenario

    path = tmp_path / "s.yaml"
    path.write_text(_STUDY + "scenarios: [{initial: fig4, duration: 3, friction: 0.4}, {initial: fig5, duration: 3}"
                             ", {initial: fig6, duration: 3, friction: .inf}, {initial: fig4, duration: 2,"
                             " friction: null}]\n")
    slipping, plain, inf, null = load_study_spec(path).scenarios
    assert (slipping.friction, plain.friction, inf.friction, null.friction) == (0.4, None, math.inf, math.inf)
    assert slipping.to_dict()["friction"] == 0.4 and "friction" not in plain.to_dict()
    row, res = run_scenario(_gains("tuned_efficient"), slipping)
    direct = _rollout(biped, _gains("tuned_efficient"), duration=3.0,
                         friction=0.4)
    assert res.metrics.friction == 0.4 and row["slip_distance"] == sum(direct.metrics.slip_distance) > 0.05
    row, res = run_scenario(_gains("tuned_efficient"), inf)
    assert math.isinf(res.metrics.friction) and "slip_distance" not in row


@pytest.mark.parametrize("bad, why", [("0", "must be > 0"), ("-1", "must be > 0"), (".nan", "expected a finite number"),
                                      ("slippery", "expected a number")])
def test_a_bad_study_friction_names_the_file_field_and_value(tmp_path, bad, why):
    path = tmp_path / "s.yaml"
    path.write_text(_STUDY + f"scenarios: [{{initial: fig4, friction: {bad}}}]\n")
    with pytest.raises(ConfigError) as err:
        load_study_spec(path)
    text = str(err.value)
    assert text.startswith(f"{path}: scenarios.0.friction = ") and why in text and "\n" not in text
    assert bad.lstrip(".") in text.lower()


def test_a_study_friction_beside_a_family_is_refused(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(_STUDY + "scenarios: [{initial: fig4, friction: 0.6, family: {episodes: 2, max_steps: 5}}]\n")
    with pytest.raises(ConfigError, match=r"scenarios\.0\.friction = 0\.6: a scenario with a family"):
        load_study_spec(path)


# a robot profile's friction_mu ------------------------------------------------------------------------------
def test_a_profile_friction_mu_is_the_default_and_friction_overrides_it(tmp_path, biped):
    slippy = wt.robot.load_robot(_profile(tmp_path, "slippy", ("friction_mu: null", "friction_mu: 0.4")))
    gains = _gains("tuned_efficient")
    on_profile = _rollout(biped, gains, duration=3.0, robot=slippy)
    direct = _rollout(biped, gains, duration=3.0, friction=0.4)
    assert on_profile.metrics.friction == 0.4 and on_profile.metrics.slip_distance == direct.metrics.slip_distance
    assert (on_profile.q == direct.q).all()
    overridden = _rollout(biped, gains, duration=3.0, robot=slippy, friction=math.inf)
    plain = _rollout(biped, gains, duration=3.0)
    assert (overridden.q == plain.q).all() and overridden.metrics.slip_distance == (0.0, 0.0)


def test_a_profile_friction_mu_reaches_the_commands(capsys, tmp_path):
    slippy = str(_profile(tmp_path, "slippy", ("friction_mu: null", "friction_mu: 0.4")))
    data = _json(capsys, ["push", "--gains", "tuned_efficient", "--sim-duration", "6", "--at", "2", "--window", "3",
                          "--workers", "1", "--json", "--robot", slippy])
    direct = _json(capsys, ["push", "--gains", "tuned_efficient", "--sim-duration", "6", "--at", "2", "--window",
                            "3", "--workers", "1", "--json", "--friction", "0.4"])
    assert data["friction"] == 0.4 and data["runs"] == direct["runs"]
    assert main(["stability", "--robot", slippy, "--method", "exact"]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1


def test_a_library_file_forwards_a_scenario_friction(tmp_path):
    """The library's studies read their scenarios as a study file's: friction: reaches them, a bad one names the
    library file and the field."""
    import yaml

    from walktune.library.spec import load_library_spec

    table2 = str(wt.config.resolve_gains_path("table2"))
    lib = {"name": "lib", "base_gains": table2, "space": {"k_d2@1": {"low": 500, "high": 900}},
           "scenarios": [{"initial": "fig4", "duration": 6, "friction": 0.6}], "objectives": [{"minimize": "cot"}],
           "speeds": [0.7, 0.81], "trials_per_speed": 4}
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(lib))
    (scenario,) = load_library_spec(path).study_spec(0.81, table2).scenarios
    assert scenario.friction == 0.6 and scenario.name == "fig4/mu0.6"
    lib["scenarios"][0]["friction"] = 0
    path.write_text(yaml.safe_dump(lib))
    with pytest.raises(ConfigError, match=rf"^{path}: scenarios\.0\.friction = 0: must be > 0$"):
        load_library_spec(path).study_spec(0.81, table2)


def test_a_study_friction_with_a_sampled_robot_is_refused(tmp_path):
    sampled = _profile(tmp_path, "sampled", ("rate: null", "rate: 500"))
    path = tmp_path / "s.yaml"
    path.write_text(_STUDY + f"robot: {sampled.name}\nscenarios: [{{initial: fig4}}, {{initial: fig5, friction: 0.8}}]\n")
    with pytest.raises(ConfigError, match=r"s\.yaml: scenarios\.1\.friction = 0\.8: robot = 'sampled\.yaml' has a"
                                          r" sampled controller"):
        load_study_spec(path)
