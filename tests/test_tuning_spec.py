"""Study files: the shipped ones load; each bad one is a one-line ConfigError
naming the file and the field."""
from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from walktune.config import data_file, repo_configs_dir
from walktune.controller.gains import Gains
from walktune.errors import ConfigError
from walktune.sim.result import Push
from walktune.tuning.spec import load_study_spec

STUDIES = repo_configs_dir().parent / "studies"
TABLE2 = repo_configs_dir() / "gains" / "table2.yaml"

GOOD = {
    "name": "tiny",
    "base_gains": str(TABLE2),
    "seed": 3,
    "n_trials": 5,
    "sampler": "tpe",
    "space": {"k_d2@1": {"low": 500, "high": 900}, "th_b": {"low": 84, "high": 91}},
    "scenarios": [{"initial": "fig4", "duration": 6},
                  {"initial": "fig5", "duration": 6, "slope": 2, "pushes": [{"at": 3, "duration": 0.2, "force": -200}]}],
    "objectives": [{"minimize": "cot"}],
    "constraints": {"target_speed": {"value": 0.81, "tol": 0.05}, "survival": {"min": 1.0}},
}


def _write(tmp_path: Path, data: dict, name: str = "study.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("name", ["quickstart", "efficient_walking", "efficient_walking_cmaes"])
def test_shipped_studies_load(name):
    spec = load_study_spec(STUDIES / f"{name}.yaml")
    assert spec.name == name and spec.actuation == "joints"
    assert spec.objectives[0].metric == "cot" and spec.objectives[0].direction == "minimize"
    assert spec.target_speed == 0.81
    assert {c.name for c in spec.constraints} == {"target_speed", "survival_time.min", "stride_spread.max"}
    base = "tuned_efficient" if name == "quickstart" else "table2"  # by name: the packaged set
    assert Path(spec.base_gains_path) == data_file("gains", f"{base}.yaml")
    assert spec.base_gains == Gains.from_yaml(TABLE2.parent / f"{base}.yaml")  # = the configs/ copy
    if name == "quickstart":  # walks from all three starts, around tuned_efficient
        assert spec.space.dimension == 3 and spec.sampler == "tpe" and 40 <= spec.n_trials <= 60
        assert [s.initial for s in spec.scenarios] == ["fig4", "fig5", "fig6"]
        assert all(6 <= s.duration <= 8 and not s.pushes for s in spec.scenarios)
        for p in spec.space.parameters:
            assert p.low <= spec.base_gains.get(p.name) <= p.high, p.name
    else:
        assert 8 <= spec.space.dimension <= 12
        assert {s.initial for s in spec.scenarios} == {"fig4", "fig5", "fig6"}
        assert sorted(p.fx for s in spec.scenarios for p in s.pushes) == [-200.0, 200.0]
        assert spec.sampler == ("pycma" if name.endswith("cmaes") else "tpe")
        # the space is centred on Table II: every base value lies inside its bounds
        for p in spec.space.parameters:
            assert p.low <= spec.base_gains.get(p.name) <= p.high, p.name


def test_good_file_fields(tmp_path):
    spec = load_study_spec(_write(tmp_path, GOOD))
    assert spec.seed == 3 and spec.n_trials == 5 and spec.storage is None
    assert spec.scenarios[1].pushes == (Push(3.0, 0.2, -200.0),) and spec.scenarios[1].slope_deg == 2.0
    assert [c.name for c in spec.constraints] == ["target_speed", "survival_time.min"]
    assert spec.identity() == load_study_spec(_write(tmp_path, dict(GOOD, n_trials=50), "b.yaml")).identity()


def test_model_error_screen_options_reach_the_score_and_the_identity(tmp_path):
    """The model_error constraint's screen options become model_error_score's
    keywords (stop_below = its min with early_stop), are part of the
    identity when given, and leave the identity of a study without them as
    it was (no 'options' key: stored studies still resume)."""
    import inspect

    from walktune.tuning.model_error_score import model_error_score

    plain = load_study_spec(_write(tmp_path, _with(constraints={"model_error": {"min": 1.0}}), "p.yaml"))
    assert plain.model_error_options == {}
    assert all("options" not in c for c in plain.identity()["constraints"])
    screen = {"min": 0.95, "draws": 100, "seed": 1, "duration": 10, "sigma": 0.1, "early_stop": True}
    spec = load_study_spec(_write(tmp_path, _with(constraints={"model_error": screen}), "s.yaml"))
    assert spec.model_error_options == {"draws": 100, "seed": 1, "duration": 10.0, "sigma": 0.1, "stop_below": 0.95}
    assert set(spec.model_error_options) <= set(inspect.signature(model_error_score).parameters)
    assert spec.identity()["constraints"][0]["options"] == {k: v for k, v in screen.items() if k != "min"}
    no_stop = load_study_spec(_write(tmp_path, _with(constraints={"model_error": {**screen, "early_stop": False}}),
                                     "n.yaml"))
    assert "stop_below" not in no_stop.model_error_options and no_stop.identity() != spec.identity()


def test_relative_base_gains_are_read_from_the_study_folder(tmp_path):
    (tmp_path / "gains").mkdir()
    (tmp_path / "gains" / "base.yaml").write_text(TABLE2.read_text())
    (tmp_path / "studies").mkdir()
    spec = load_study_spec(_write(tmp_path / "studies", dict(GOOD, base_gains="../gains/base.yaml")))
    assert Path(spec.base_gains_path) == tmp_path / "gains" / "base.yaml"


def _with(**changes):
    data = {k: v for k, v in GOOD.items()}
    for key, value in changes.items():
        if value is None:
            data.pop(key)
        else:
            data[key] = value
    return data


BAD = [
    (_with(sampler_name="tpe"), "sampler_name: unknown key"),
    (_with(n_trials=None), "n_trials: missing"),
    (_with(space={"k_d9@1": {"low": 1, "high": 2}}), "space.k_d9@1: unknown gain name"),
    (_with(space={"th_l@4": {"low": 1, "high": 2}}), "space.th_l@4: unknown gain name"),
    (_with(space={"k_d2@1": {"low": 900, "high": 500}}), "space.k_d2@1.low = 900"),
    (_with(space={"k_d2@1": {"low": 500}}), "space.k_d2@1.high: missing"),
    (_with(space={}), "space: empty"),
    (_with(sampler="bayes"), "sampler = 'bayes': expected one of"),
    (_with(sampler={"name": "tpe", "n_start": 3}), "sampler.n_start: unknown option of the tpe sampler"),
    (_with(sampler={"name": "pycma", "sigma0": 3}), "sampler.sigma0 = 3"),
    (_with(sampler="cmaes", objectives=[{"minimize": "cot"}, {"maximize": "speed"}]), "sampler = 'cmaes'"),
    (_with(base_gains="no/such/gains.yaml"), "base_gains = 'no/such/gains.yaml': file not found"),
    (_with(scenarios=[{"initial": "fig7"}]), "scenarios.0.initial = 'fig7'"),
    (_with(scenarios=[{"initial": "fig4", "duration": 5, "pushes": [{"at": 6, "duration": 0.2, "force": 1}]}]),
     "scenarios.0.pushes.0.at = 6"),
    (_with(scenarios=[{"initial": "fig4", "pushes": [{"at": 1, "duration": 0.2}]}]),
     "scenarios.0.pushes.0.force: missing"),
    (_with(scenarios=[]), "scenarios: empty"),
    (_with(objectives=[{"minimize": "beauty"}]), "objectives.0.minimize = 'beauty': unknown metric"),
    (_with(objectives=[{"minimize": "cots"}]), "unknown metric (one of survived, survival_time, cot,"),
    (_with(objectives=[{"minimize": "cots"}]), "; did you mean cot?"),
    (_with(constraints={"target_sped": {"value": 0.8, "tol": 0.05}}),
     "constraints.target_sped = 'target_sped': unknown metric (one of target_speed, survived,"),
    (_with(constraints={"target_sped": {"value": 0.8, "tol": 0.05}}), "; did you mean target_speed?"),
    (_with(objectives=[{"minimize": "cot", "maximize": "speed"}]), "objectives.0: give exactly one"),
    (_with(constraints={"target_speed": {"value": 0.8}}), "constraints.target_speed.tol: missing"),
    (_with(constraints={"speed": {"above": 1}}), "constraints.speed.above: unknown key"),
    (_with(constraints={"model_error": {"min": 0.9, "draws": 0}}), "constraints.model_error.draws = 0: must be >= 1"),
    (_with(constraints={"model_error": {"min": 0.9, "draws": 2.5}}), "constraints.model_error.draws = 2.5: expected a"),
    (_with(constraints={"model_error": {"min": 0.9, "seed": -1}}), "constraints.model_error.seed = -1: must be >= 0"),
    (_with(constraints={"model_error": {"min": 0.9, "duration": 0}}), "constraints.model_error.duration = 0"),
    (_with(constraints={"model_error": {"min": 0.9, "sigma": -0.1}}), "constraints.model_error.sigma = -0.1"),
    (_with(constraints={"model_error": {"min": 0.9, "early_stop": "yes"}}),
     "constraints.model_error.early_stop = 'yes': expected true or false"),
    (_with(constraints={"model_error": {"max": 0.9, "early_stop": True}}),
     "constraints.model_error.early_stop = true: needs min:"),
    (_with(constraints={"model_error": {"draws": 50}}), "constraints.model_error: give min: and/or max:"),
    (_with(constraints={"floquet_max": {"max": 0.8, "draws": 50}}), "constraints.floquet_max.draws: unknown key"),
    (_with(n_trials=0), "n_trials = 0: must be >= 1"),
    (_with(seed=1.5), "seed = 1.5: expected a whole number"),
    (_with(actuation="muscles"), "actuation = 'muscles'"),
    (_with(name="my study"), "name = 'my study'"),
]


@pytest.mark.parametrize("data, expected", BAD, ids=[e for _, e in BAD])
def test_bad_study_files_are_one_line_errors_naming_file_and_field(tmp_path, data, expected):
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_study_spec(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: "), message
    assert expected in message, message


BAD_SAMPLER_OPTIONS = [
    ("tpe", "n_startup_trials", "ten", "expected a whole number >= 0"),
    ("tpe", "n_startup_trials", -5, "out of range: expected a whole number >= 0"),
    ("tpe", "n_startup_trials", float("nan"), "expected a whole number >= 0"),
    ("tpe", "n_startup_trials", 2.5, "expected a whole number >= 0"),
    ("tpe", "multivariate", "yes", "expected true or false"),
    ("tpe", "prior_weight", 0, "out of range: expected a number > 0"),
    ("cmaes", "sigma0", float("nan"), "expected a finite number > 0 and <= 1"),
    ("cmaes", "sigma0", 0, "out of range"),
    ("cmaes", "sigma0", "ten", "expected a finite number"),
    ("cmaes", "popsize", 1, "out of range: expected a whole number >= 2"),
    ("cmaes", "n_startup_trials", True, "expected a whole number"),
    ("nsga2", "population_size", 1, "out of range: expected a whole number >= 2"),
    ("nsga2", "crossover_prob", 1.5, "out of range: expected a number >= 0 and <= 1"),
    ("nsga2", "mutation_prob", float("inf"), "expected a finite number"),
    ("pycma", "sigma0", float("nan"), "expected a finite number >= 1e-06 and <= 1"),
    ("pycma", "popsize", "12", "expected a whole number >= 2"),
    ("random", "n_startup_trials", 3, "unknown option: the random sampler takes no options"),
    ("tpe", "n_startup", 3, "unknown option of the tpe sampler (allowed: n_startup_trials"),
    ("cmaes", "gamma", 3, "unknown option of the cmaes sampler"),
]


@pytest.mark.parametrize("sampler, key, value, expected", BAD_SAMPLER_OPTIONS,
                         ids=[f"{s}-{k}-{v}" for s, k, v, _ in BAD_SAMPLER_OPTIONS])
def test_a_sampler_option_of_the_wrong_type_or_range_is_one_line_naming_file_field_value(
        tmp_path, sampler, key, value, expected):
    path = _write(tmp_path, _with(sampler={"name": sampler, key: value}))
    with pytest.raises(ConfigError) as info:
        load_study_spec(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: sampler.{key}"), message
    assert expected in message, message
    if "unknown" not in expected:
        from walktune.config import show_value
        assert f"sampler.{key} = {show_value(value)}:" in message, message


def test_a_misspelt_sampler_option_says_did_you_mean(tmp_path):
    path = _write(tmp_path, _with(sampler={"name": "tpe", "n_startup_trial": 3}))
    with pytest.raises(ConfigError, match="did you mean n_startup_trials"):
        load_study_spec(path)


def test_every_declared_sampler_option_is_a_keyword_optuna_takes_and_a_valid_set_builds(tmp_path):
    import inspect

    from walktune.tuning.sampler_options import SAMPLER_OPTIONS
    from walktune.tuning.samplers import make_sampler, optuna_sampler_class

    valid = {"tpe": {"n_startup_trials": 0, "n_ei_candidates": 1, "prior_weight": 0.5, "multivariate": True,
                     "group": True, "constant_liar": False},
             "nsga2": {"population_size": 2, "mutation_prob": None, "crossover_prob": 1.0, "swapping_prob": 0.0},
             "cmaes": {"sigma0": 1.0, "n_startup_trials": 0, "popsize": 2, "use_separable_cma": True},
             "random": {}, "pycma": {"sigma0": 1e-6, "popsize": 2}}
    for name, options in SAMPLER_OPTIONS.items():
        if name != "pycma":
            params = inspect.signature(optuna_sampler_class(name)).parameters
            assert set(options) <= set(params), name
        spec = load_study_spec(_write(tmp_path, _with(sampler={"name": name, **valid[name]}), f"{name}.yaml"))
        assert dict(spec.sampler_options) == valid[name]
        if name != "pycma":
            assert make_sampler(spec, 0) is not None


def test_missing_and_malformed_study_files(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_study_spec(tmp_path / "nope.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_study_spec(bad)


def test_the_cma_start_is_the_base_gains_and_mid_range_for_a_tied_name_whose_legs_differ(tmp_path):
    """pycma starts from the base gains in the unit box: th_b at (th_b - low) / (high - low); k_d2@1, tied
    over both legs while the base's legs differ (Gains.get's ConfigError), at the middle, 0.5. Any other
    exception of the base is a bug and is raised, never turned into a start point."""
    import copy
    from dataclasses import replace

    from walktune.tuning.study_runtime.pycma_loop import _start_point

    data = yaml.safe_load(TABLE2.read_text())
    states = data.pop("states")
    left = copy.deepcopy(states)
    left[1]["k_d2"] = states[1]["k_d2"] + 100
    gains = tmp_path / "legs.yaml"
    gains.write_text(yaml.safe_dump({**data, "right": {"states": states}, "left": {"states": left}}, sort_keys=False))
    spec = load_study_spec(_write(tmp_path, dict(GOOD, base_gains=str(gains))))
    x0 = dict(zip([p.name for p in spec.space.parameters], _start_point(spec)))
    assert x0["th_b"] == pytest.approx((data["th_b"] - 84) / (91 - 84), abs=1e-12)
    assert x0["k_d2@1"] == pytest.approx(0.5, abs=1e-12)

    class Broken:
        def get(self, name):
            raise RuntimeError("a bug")

    with pytest.raises(RuntimeError, match="a bug"):
        _start_point(replace(spec, base_gains=Broken()))
