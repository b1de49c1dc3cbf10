"""The speed library (walktune.library, `walktune library`): the file, the
early stop of the model-error check, a whole build on the fake rollout
(warm starts, verification order, export, resume, report), and every
exported entry of configs/gains/speeds re-simulated against its header."""
from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import yaml

from walktune.cli import main
from walktune.config import repo_configs_dir
from walktune.errors import ConfigError
from walktune.library import (
    CheckResult,
    build_library,
    check_model_error,
    format_report,
    library_rows,
    load_entry,
    load_library_spec,
    measure,
)
from walktune.library.spec import ModelErrorCheck
from walktune.tuning.evaluate import Scenario
from walktune.testing.fake import fake_margin, fake_rollout
from walktune.tuning.results import load_study

REPO = repo_configs_dir().parent
LIBRARY = REPO / "studies" / "speed_library.yaml"
ENTRIES = sorted((REPO / "configs" / "gains" / "speeds").glob("v*.yaml"))
#: The figures an entry's header gives that a re-simulation must reproduce, with their relative tolerance.
#: Measured on the eight entries (recorded by the code of 2026-12-17, re-simulated by this one): speed, the
#: costs, double_support and peak_torque within 6.3e-5 (v1.20's double_support; most within 1e-7), floquet_max
#: within 2.5e-4 (v0.81): 1e-3 leaves a factor 4 to 16 (it was 1e-2). The push margins came back equal; they are
#: bisected to 5 N (`stability.margins.RESOLUTION`), so one step of the bisection is 1 % of a 500 N margin: 1e-2.
REPRODUCED = {"speed": 1e-3, "cot_positive": 1e-3, "cot_elements": 1e-3, "double_support": 1e-3, "peak_torque": 1e-3,
              "floquet_max": 1e-3, "push_forward": 1e-2, "push_backward": 1e-2}


def _library_data() -> dict:
    """studies/speed_library.yaml as data, its per_speed base_gains made absolute (for a copy elsewhere)."""
    data = yaml.safe_load(LIBRARY.read_text())
    for value in (data.get("per_speed") or {}).values():
        if "base_gains" in value:
            value["base_gains"] = str(LIBRARY.parent / value["base_gains"])
    return data


def assert_reproduces(path: Path, rollout=None) -> None:
    """Re-simulate an exported entry on the three starts: it walks from all
    of them, and every header figure comes back within its tolerance (REPRODUCED)."""
    gains, meta = load_entry(path)
    header = path.read_text().split("\n# made by: ")[0]
    assert meta["figures"]["cot_positive"] is not None
    assert f"cot_positive {meta['figures']['cot_positive']:.4g}" in header  # the comment shows the stored figure
    scenarios = [Scenario(s, 10.0) for s in ("fig4", "fig5", "fig6")]
    again = measure(gains, scenarios, actuation=meta["actuation"], rollout=rollout)
    assert again["walked"] and all(p["status"] == "walking" for p in again["per_start"].values())
    for start, p in again["per_start"].items():
        assert abs(p["speed"] - meta["speed"]) <= meta["speed_tol"] + 1e-9, start
    for key, rel in REPRODUCED.items():
        assert again[key] == pytest.approx(meta["figures"][key], rel=rel), key
    checks = {c["name"]: c for c in meta["checks"]}
    assert all(c["passed"] for c in checks.values()) and {"starts", "pushes", "model_error"} <= set(checks)
    assert checks["model_error"]["figures"]["walked"] >= 90 * checks["model_error"]["figures"]["draws"] / 100


@pytest.mark.slow
@pytest.mark.parametrize("path", ENTRIES, ids=[p.stem for p in ENTRIES])
def test_exported_entry_reproduces_its_header(path):
    """Every file of configs/gains/speeds, on the simulator (about 4 s each here:
    three 10 s rollouts, the Floquet multipliers, both push margins)."""
    assert_reproduces(path)


def test_the_library_has_a_verified_entry_at_081():
    """The library's headline speed (0.81 m/s) has a real entry (re-simulated above)."""
    assert REPO / "configs" / "gains" / "speeds" / "v0.81.yaml" in ENTRIES


def test_fake_build_entry_reproduces_its_header(fake_library):
    """The same check on an entry of a small fake build (the checks' logic,
    without the simulator)."""
    [out] = build_library(fake_library, speeds=[0.7], progress=False, rollout=fake_rollout, checks=FakeChecks())
    assert out.status == "exported", out
    assert_reproduces(Path(out.entry), rollout=fake_rollout)


def test_the_library_file_loads_in_build_order():
    lib = load_library_spec(LIBRARY)
    assert lib.speeds[0] == lib.first_speed == 0.81
    assert sorted(lib.speeds) == [0.6, 0.7, 0.8, 0.81, 0.9, 1.0, 1.1, 1.2]
    dist = [abs(v - 0.81) for v in lib.speeds]
    assert dist == sorted(dist)
    # each speed warm-starts from the nearest speed between it and 0.81, built before it
    assert {v: lib.neighbour(v) for v in lib.speeds} == {0.81: None, 0.8: 0.81, 0.9: 0.81, 0.7: 0.8, 1.0: 0.9,
                                                         0.6: 0.7, 1.1: 1.0, 1.2: 1.1}
    assert lib.actuation == "joints" and lib.model_error.draws == 100 and lib.model_error.walked_min == 90
    assert lib.pushes.force == 200 and lib.pushes.duration == 0.2 and lib.candidates >= 1


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["constraints"].update(target_speed={"value": 1, "tol": 1}), "constraints.target_speed"),
    (lambda d: d.update(speeds=[0.8, 0.801]), "round to the same"),
    (lambda d: d.update(first_speed=0.5), "first_speed"),
    (lambda d: d.update(trials_per_speed=0), "trials_per_speed"),
    (lambda d: d.update(trials_from_entry=1.5), "trials_from_entry"),
    (lambda d: d.update(max_trials=0), "max_trials = 0: must be >= 1"),
    (lambda d: d.update(per_speed={0.9: {"max_trials": "many"}}), "per_speed.0.9.max_trials"),
    (lambda d: d.update(trials_per_speed=80, max_trials=40), "max_trials = 40: below trials_per_speed \\(80\\)"),
    (lambda d: (d.pop("max_trials", None), d.update(trials_per_speed=20, trials_from_entry=20,
                                                    per_speed={0.9: {"trials": 30, "max_trials": 25}})),
     "per_speed.0.9.max_trials = 25: below per_speed.0.9.trials \\(30\\)"),
    (lambda d: d["space"].update(nope={"low": 0, "high": 1}), "nope"),
    (lambda d: d.update(objectives=[{"maximize": "speed"}]), "minimizes cot"),
    (lambda d: d["verify"]["model_error"].update(walked_min=101), "walked_min"),
    (lambda d: d.update(colour="red"), "colour"),
    (lambda d: d.update(per_speed={0.65: {"trials": 3}}), "per_speed.0.65"),
    (lambda d: d.update(per_speed={0.81: {"colour": 1}}), "per_speed.0.81.colour"),
    (lambda d: d.update(per_speed={0.81: {"trials": 0}}), "per_speed.0.81.trials"),
    (lambda d: d.update(per_speed={0.9: {"sampler": {"sigma0": "big"}}}), "sigma0"),
    (lambda d: d.update(per_speed={0.81: {"constraints": [1]}}), "per_speed.0.81.constraints = \\[1\\]"),
    (lambda d: d.update(per_speed={0.81: {"constraints": {"target_speed": {"value": 1, "tol": 1}}}}),
     "per_speed.0.81.constraints.target_speed: set by the library"),
    (lambda d: d.update(per_speed={0.81: {"constraints": {"push_margin": {"least": 3}}}}),
     "per_speed.0.81.constraints.push_margin.least: unknown key"),
    (lambda d: d.update(per_speed={0.81: {"constraints": {"model_error": {"min": 0.9, "draws": 0}}}}),
     "per_speed.0.81.constraints.model_error.draws = 0: must be >= 1"),
    (lambda d: d.update(per_speed={0.81: {"base_gains": "no/such/start.yaml"}}),
     "per_speed.0.81.base_gains = 'no/such/start.yaml': file not found"),
    (lambda d: d.update(per_speed={0.81: {"base_gains": 3}}), "per_speed.0.81.base_gains = 3: expected a gain file"),
])
def test_bad_library_files_are_one_line_errors(tmp_path, edit, message, capsys):
    data = _library_data()
    data["base_gains"] = str(REPO / "configs" / "gains" / "tuned_efficient.yaml")
    edit(data)
    assert_one_line_library_error(tmp_path, data, message, capsys)
    assert not (tmp_path / "results").exists()


def assert_one_line_library_error(tmp_path, data, message, capsys):
    """The library file `data`, written to tmp_path/bad.yaml, is refused with
    a one-line ConfigError matching `message` that names the file, and
    `walktune library FILE --report` exits 2 with one line on stderr."""
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match=message) as exc:
        load_library_spec(path)
    assert str(path) in str(exc.value) and "\n" not in str(exc.value)
    assert main(["library", str(path), "--report"], rollout=fake_rollout) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_per_speed_sets_that_speeds_sampler_options_and_trials(tmp_path):
    """per_speed: overrides the sampler options and the trial count of its
    speed's generated study only (read back through load_study_spec)."""
    from walktune.tuning.spec import load_study_spec

    data = _library_data()
    data["base_gains"] = str(REPO / "configs" / "gains" / "tuned_efficient.yaml")
    data.update(work_dir=str(tmp_path / "work"), trials_per_speed=50, trials_from_entry=20,
                per_speed={0.81: {"sampler": {"sigma0": 0.02}, "trials": 7}, 1.2: {"trials": 90}})
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(data))
    lib = load_library_spec(path)
    base = data["base_gains"]
    first = load_study_spec(lib.study_file(0.81, base))
    assert first.n_trials == 7 and first.sampler_options["sigma0"] == 0.02
    assert first.sampler_options["popsize"] == data["sampler"]["popsize"]   # the shared options kept
    far = load_study_spec(lib.study_file(1.2, base, from_entry=True))
    assert far.n_trials == 90 and far.sampler_options["sigma0"] == data["sampler"]["sigma0"]
    plain = load_study_spec(lib.study_file(0.9, base, from_entry=True))
    assert plain.n_trials == 20 and plain.sampler_options["sigma0"] == data["sampler"]["sigma0"]


def test_per_speed_constraints_and_base_gains_reach_that_speeds_study_only(tmp_path):
    """per_speed constraints: go over the shared constraint of the same name
    (with the model_error screen's options) in that speed's generated study
    only; per_speed base_gains is read from the library file's folder."""
    from walktune.tuning.spec import load_study_spec

    data = _library_data()
    data["base_gains"] = str(REPO / "configs" / "gains" / "tuned_efficient.yaml")
    (tmp_path / "start.yaml").write_text((REPO / "configs" / "gains" / "table2.yaml").read_text())
    screen = {"min": 0.95, "draws": 60, "seed": 1, "duration": 10, "early_stop": True}
    data.update(work_dir=str(tmp_path / "work"),
                per_speed={0.81: {"constraints": {"push_margin": {"min": 370}, "model_error": screen},
                                  "base_gains": "start.yaml"}})
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(data))
    lib = load_library_spec(path)
    assert lib.base_gains_of(0.81) == str(tmp_path / "start.yaml") and lib.base_gains_of(0.9) is None
    first = load_study_spec(lib.study_file(0.81, lib.base_gains_of(0.81)))
    bounds = {c.name: c.bound for c in first.constraints}
    assert bounds["push_margin.min"] == 370 and bounds["model_error.min"] == 0.95
    assert bounds["floquet_max.max"] == 0.8 and bounds["target_speed"] == lib.speed_tol  # the shared ones kept
    assert first.model_error_options == {"draws": 60, "seed": 1, "duration": 10.0, "stop_below": 0.95}
    assert set(first.on_demand_scores) == {"floquet_max", "push_margin", "model_error"}
    other = load_study_spec(lib.study_file(0.9, data["base_gains"], from_entry=True))
    assert {c.name: c.bound for c in other.constraints}["model_error.min"] == 1.0
    assert other.model_error_options == {} and "push_margin" not in other.on_demand_scores


def test_per_speed_base_gains_is_the_warm_start_of_its_speed(fake_library):
    """A speed whose per_speed names base_gains starts there (its warm-start
    file holds those gains), not from the neighbour's result."""
    from walktune.controller.gains import Gains

    start = Path(lib_source(fake_library)).parent / "start.yaml"
    start.write_text((REPO / "configs" / "gains" / "tuned_efficient.yaml").read_text())
    data = yaml.safe_load(Path(lib_source(fake_library)).read_text())
    data["per_speed"] = {0.76: {"base_gains": "start.yaml", "trials": 4}}
    Path(lib_source(fake_library)).write_text(yaml.safe_dump(data, sort_keys=False))
    lib = load_library_spec(lib_source(fake_library))
    [out] = build_library(lib, speeds=[0.76], progress=False, rollout=fake_rollout, checks=FakeChecks())
    assert out.warm_from == f"per_speed base gains {start}" and out.trials == 4
    warm = Gains.from_yaml(lib.work_dir / "warm" / "v0.76.yaml")
    assert warm.to_dict()["states"] == Gains.from_yaml(start).to_dict()["states"]


def test_model_error_check_stops_at_the_first_fall_it_cannot_take():
    check = ModelErrorCheck(draws=100, walked_min=90)
    falls = {3, 17, 18, 40, 41, 42, 43, 60, 61, 62, 63, 64, 80}   # the 11th fall is draw 63
    seen = []

    def run_draws(_gains, batch):
        seen.extend(batch)
        return [i not in falls for i in batch]

    r = check_model_error(None, check, actuation="joints", draws=list(range(100)), run_draws=run_draws, chunk=10)
    assert not r.passed and r.figures["run"] == 64 and r.figures["fell"] == 11 and r.figures["walked"] == 53
    assert seen == list(range(70))   # chunks of 10: it stopped after the chunk holding draw 63
    ok = check_model_error(None, check, actuation="joints", draws=list(range(100)),
                           run_draws=lambda g, b: [i not in set(list(falls)[:10]) for i in b])
    assert ok.passed and ok.figures["walked"] == 90 and ok.figures["run"] == 100
    assert "90/100" in ok.summary


def test_a_model_error_draw_that_raises_is_an_error_never_a_fall():
    """A draw whose rollout raises (here a q0 of 3 coordinates instead of 9: the simulator refuses it) is
    not a fall that fails the check: check_model_error raises RolloutError naming the draw, as the MFPT
    check and the tuning's model-error score do (the batch runner turns the exception into status
    'error')."""
    from walktune.batch.runner import RolloutTask, run_batch
    from walktune.controller.gains import Gains
    from walktune.errors import RolloutError

    gains = Gains.from_yaml(REPO / "configs" / "gains" / "table2.yaml")
    bad = RolloutTask("draw 7 (bad q0)", gains, (0.0, 0.0, 0.0), 0.1, "joints")
    assert run_batch([bad])[0].status == "error"  # the runner's own verdict, which the check used to count as a fall
    with pytest.raises(RolloutError, match=r"^model_error check: draw 7 \(bad q0\) raised: "):
        check_model_error(gains, ModelErrorCheck(draws=1, walked_min=0), actuation="joints", draws=[bad])


class FakeChecks:
    """Stand-in for the simulator's checks on the fake landscape: pushes pass
    with margin > 0.2; the model error (20 draws, 18 needed) walks every draw
    with margin > 0.5, else one in three falls."""

    def __init__(self):
        self.calls = 0

    def run(self, gains):
        self.calls += 1
        m = fake_margin(gains)
        out = [CheckResult("pushes", m > 0.2, f"fake pushes (margin {m:.3f})", {"recovered": 6 * (m > 0.2),
                                                                             "total": 6})]
        if out[0].passed:
            out.append(check_model_error(gains, ModelErrorCheck(draws=20, walked_min=18), actuation="joints",
                                         draws=list(range(20)), run_draws=lambda g, b: [m > 0.5 or i % 3 > 0
                                                                                       for i in b]))
        return out


@pytest.fixture
def fake_library(tmp_path):
    data = {
        "name": "fakelib", "base_gains": str(REPO / "configs" / "gains" / "table2.yaml"), "actuation": "joints",
        "seed": 3, "speeds": [0.7, 0.76], "first_speed": 0.7, "speed_tol": 0.05, "trials_per_speed": 16,
        "trials_from_entry": 8,
        "work_dir": str(tmp_path / "work"), "out_dir": str(tmp_path / "speeds"),
        "sampler": {"name": "pycma", "sigma0": 0.15, "popsize": 4},
        "space": {"k_d2@1": {"low": 500, "high": 1000}, "th_l@1": {"low": 60, "high": 76},
                  "th_b": {"low": 82, "high": 92}},
        "scenarios": [{"initial": s, "duration": 10} for s in ("fig4", "fig5", "fig6")],
        "objectives": [{"minimize": "cot"}],
        "constraints": {"survival_time": {"min": 1.0}, "floquet_max": {"max": 0.8}, "model_error": {"min": 1.0}},
        "verify": {"candidates": 3, "model_error": {"draws": 20, "walked_min": 18}},
    }
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return load_library_spec(path)


def test_fake_build_warm_starts_verifies_exports_and_resumes(fake_library):
    lib = fake_library
    checks = FakeChecks()
    reported = []   # each speed's outcome as it is done: before the next speed's study exists
    outcomes = build_library(lib, progress=False, rollout=fake_rollout, checks=checks, command="walktune library X",
                             on_outcome=lambda o: reported.append((o, (lib.work_dir / "studies" / "v0.76.yaml")
                                                                   .is_file())))
    assert [o for o, _ in reported] == outcomes and [later for _, later in reported] == [False, True]
    by_speed = {o.speed: o for o in outcomes}
    assert [o.speed for o in outcomes] == [0.7, 0.76]
    first, second = by_speed[0.7], by_speed[0.76]
    # the first speed runs trials_per_speed trials; one started from its neighbour's entry trials_from_entry
    assert first.trials == 16 and second.trials == 8 and first.status == "exported", first
    assert "base gains" in first.warm_from and f"entry {lib.out_dir / 'v0.70.yaml'}" == second.warm_from
    # candidates are verified best cot first, and only until one passes
    cots = [c["cot"] for c in first.candidates]
    assert cots == sorted(cots) and all(c["checks"][0]["name"] == "starts" for c in first.candidates)
    assert all(c["passed"] for c in first.candidates[-1]["checks"])
    assert not any(all(k["passed"] for k in c["checks"]) for c in first.candidates[:-1])
    # the exported entry: its trial's gains, within speed of the target from every start, header == provenance
    path = Path(first.entry)
    gains, meta = load_entry(path)
    assert meta["speed"] == 0.7 and meta["command"] == "walktune library X"
    assert path.read_text().startswith("# walktune speed library: 0.70 m/s in `joints`")
    study = load_study(lib.study_name(0.7), lib.storage)
    trial = study.trials[first.candidates[-1]["trial"]]
    assert meta["figures"]["cot_positive"] == pytest.approx(trial.user_attrs["scores"]["cot"], rel=1e-12)
    assert all(gains.get(k) == pytest.approx(v) for k, v in trial.params.items())
    assert_reproduces(path, rollout=fake_rollout)
    # the second speed started from the first entry (its warm-start file is that entry's gains)
    warm = load_library_spec(lib.source)  # reloading the file changes nothing
    assert warm.speeds == lib.speeds
    # resume: nothing is re-run, entries are kept
    calls = checks.calls
    again = build_library(lib, progress=False, rollout=fake_rollout, checks=checks)
    assert checks.calls == calls
    for o in again:
        assert o.status == ("already exported" if by_speed[o.speed].entry else by_speed[o.speed].status)
    report = format_report(lib)
    rows = library_rows(lib)
    assert rows and rows[0]["target"] == 0.7 and f"{rows[0]['cot_positive']:.3f}" in report


class ScriptedChecks:
    """Checks whose first `fail` runs fail and the later ones pass (one
    scripted 'pushes' result each), counting the runs."""

    def __init__(self, fail):
        self.fail, self.calls = fail, 0

    def run(self, gains):
        self.calls += 1
        return [CheckResult("pushes", self.calls > self.fail, f"scripted run {self.calls}", {})]


@pytest.mark.parametrize("max_trials, fail, trials, status", [
    (None, 3, 16, "no verified candidate"),   # no max_trials: the study stops at its trial count
    (40, 3, 32, "exported"),                  # one more round of 16 trials, then a new candidate passes
    (40, 10 ** 6, 40, "no verified candidate"),  # nothing passes: 16, 32, then the cap of 40
])
def test_a_speed_that_verifies_nothing_runs_on_to_max_trials(fake_library, max_trials, fail, trials, status):
    """max_trials: a speed whose candidates all fail runs its study on, its
    trial count more at a time, checking verify.candidates more candidates
    each round (a candidate's checks run once), until one passes or the
    study has max_trials trials."""
    data = yaml.safe_load(Path(lib_source(fake_library)).read_text())
    if max_trials is not None:
        data["max_trials"] = max_trials
    Path(lib_source(fake_library)).write_text(yaml.safe_dump(data, sort_keys=False))
    lib = load_library_spec(lib_source(fake_library))
    checks = ScriptedChecks(fail)
    [out] = build_library(lib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=checks)
    assert (out.trials, out.status) == (trials, status), out
    rounds = {16: 1, 32: 2, 40: 3}[trials]
    assert out.feasible >= 3 * rounds   # enough feasible trials that every round had new candidates
    listed = [c["trial"] for c in out.candidates]
    assert len(listed) == len(set(listed)) and (status == "exported") == (out.entry is not None)
    if status != "exported":
        assert len(listed) == 3 * rounds   # verify.candidates more each round, cheapest first
        assert [c["cot"] for c in out.candidates] == sorted(c["cot"] for c in out.candidates)
        # the simulator's checks ran once for each recorded candidate within the speed band (the free starts
        # check first); a cheaper trial of a later round can push an earlier round's candidate off the list
        records = [json.loads(p.read_text()) for p in (lib.work_dir / "verified" / "v0.70").glob("trial*.json")]
        assert checks.calls == sum(len(r["checks"]) > 1 for r in records) and len(records) >= len(listed)
    else:   # round 1 ran (at most) the three failing checks; round 2's first new candidate passed
        assert [c["checks"][-1]["passed"] for c in out.candidates].count(True) == 1
        assert out.candidates[-1]["checks"][-1]["summary"] == "scripted run 4"
        again = build_library(lib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=checks)
        assert again[0].status == "already exported" and checks.calls == 4


def test_fake_build_stops_at_its_timeout_and_resumes_to_the_same_study(fake_library):
    lib = fake_library
    out = build_library(lib, progress=False, rollout=fake_rollout, checks=FakeChecks(), timeout=1e-9,
                        speeds=[0.7])
    assert [o.status for o in out] == ["timeout"]
    partial = build_library(lib, progress=False, rollout=fake_rollout, checks=FakeChecks(), speeds=[0.7])
    assert partial[0].trials == 16 and math.isfinite(partial[0].elapsed)


def test_cli_report_and_bad_speed(fake_library, capsys):
    assert main(["library", lib_source(fake_library), "--report"]) == 0
    text = capsys.readouterr().out
    assert "0 of 2 speeds verified" in text and "0.70 m/s: not built yet" in text
    assert main(["library", lib_source(fake_library), "--speeds", "0.9"]) == 2
    assert "--speeds = 0.9" in capsys.readouterr().err


def lib_source(lib) -> str:
    return str(lib.source)


@pytest.mark.slow  # about 6 s in the full run
def test_model_error_check_counts_like_the_fig12_experiment():
    """On the simulator, a few short draws: the check's count equals
    `walktune.experiments.uncertainty.run_uncertainty` on the same gains,
    draws and seed (the same PD rule, run by other code)."""
    from walktune.controller.gains import Gains
    from walktune.experiments.gaits import GaitSpec
    from walktune.experiments.uncertainty import run_uncertainty

    gains = Gains.from_yaml(REPO / "configs" / "gains" / "tuned_efficient.yaml")
    check = ModelErrorCheck(draws=4, sigma=0.3, seed=5, walked_min=1, duration=3.0)
    mine = check_model_error(gains, check, actuation="joints")
    ref = run_uncertainty(trials=4, sigma=0.3, seed=5, modes=("joints",), duration=3.0,
                          gait=GaitSpec("x", "", "table2", "fig4", gain_set=gains))["joints"]
    assert mine.figures["walked"] == ref.walked and mine.figures["run"] == 4
    assert mine.passed == (ref.walked >= 1)


@pytest.mark.slow
def test_push_check_runs_the_six_pushes_of_fig11():
    from walktune.controller.gains import Gains
    from walktune.library import check_pushes
    from walktune.library.spec import PushCheck

    gains = Gains.from_yaml(REPO / "configs" / "gains" / "tuned_efficient.yaml")
    r = check_pushes(gains, PushCheck(sim_duration=9.0, window=3.0), actuation="joints")
    assert r.figures["total"] == 6 and 0 <= r.figures["recovered"] <= 6
    assert r.passed == (r.figures["recovered"] == 6) and f"{r.figures['recovered']}/6" in r.summary


def test_cli_build_prints_each_speed_and_the_time(tmp_path, capsys, monkeypatch):
    """`walktune library` end to end on the fake rollout, at a speed the fake
    landscape cannot reach: no feasible trial, so nothing is checked or exported."""
    data = _library_data()
    data.update(base_gains=str(REPO / "configs" / "gains" / "table2.yaml"), speeds=[2.5], first_speed=2.5,
                trials_per_speed=4, max_trials=8, work_dir=str(tmp_path / "work"), out_dir=str(tmp_path / "speeds"))
    data.pop("per_speed", None)   # its speeds are the real file's
    data["sampler"]["popsize"] = 4
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(data))
    assert main(["library", str(path), "--no-progress"], rollout=fake_rollout) == 0
    text = capsys.readouterr().out
    assert "2.50 m/s: no feasible trial (8 trials, 0 feasible" in text   # 4 trials, nothing: 4 more (max_trials)
    assert "library: 0 of 1 speeds have an entry; this run took" in text
    assert not (tmp_path / "speeds").exists()
    assert main(["library", str(path), "--report"], rollout=fake_rollout) == 0
    assert "2.50 m/s: no feasible trial (8 trials, 0 feasible" in capsys.readouterr().out


@pytest.mark.parametrize("need, exported", [(150.0, True), (250.0, False)])
def test_min_push_margin_is_checked_first_and_only_where_asked(fake_library, need, exported):
    """per_speed min_push_margin (the fake rollout's margin is 200 N for a gait
    that walks): below it every candidate stops at the push_margin check,
    before the expensive checks; above it the entry records the check."""
    data = yaml.safe_load(Path(lib_source(fake_library)).read_text())
    data["per_speed"] = {0.7: {"min_push_margin": need, "candidates": 2}}
    Path(lib_source(fake_library)).write_text(yaml.safe_dump(data, sort_keys=False))
    lib = load_library_spec(lib_source(fake_library))
    assert lib.min_push_margin(0.7) == need and lib.min_push_margin(0.76) is None and lib.candidates_of(0.7) == 2
    checks = FakeChecks()
    [out] = build_library(lib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=checks)
    names = [[c["name"] for c in cand["checks"]] for cand in out.candidates]
    assert names and len(out.candidates) <= 2
    assert all(n[:2] == ["starts", "push_margin"] for n in names if len(n) > 1)
    margins = [c for cand in out.candidates for c in cand["checks"] if c["name"] == "push_margin"]
    assert margins and all(c["figures"]["forward"] == 200.0 and c["passed"] == exported for c in margins)
    if exported:
        assert out.status == "exported" and checks.calls >= 1
        assert "push_margin" in {c["name"] for c in load_entry(out.entry)[1]["checks"]}
    else:
        assert out.status == "no verified candidate" and checks.calls == 0 and out.entry is None


def test_cli_work_dir_and_out_dir_override_the_file(fake_library, tmp_path, capsys, monkeypatch):
    """--work-dir and --out-dir: a trial build under other folders, the
    file's work_dir and out_dir untouched."""
    data = yaml.safe_load(Path(lib_source(fake_library)).read_text())
    data.update(speeds=[2.5], first_speed=2.5, trials_per_speed=4)
    path = tmp_path / "lib2.yaml"
    path.write_text(yaml.safe_dump(data))
    work, out = tmp_path / "other_work", tmp_path / "other_out"
    assert main(["library", str(path), "--no-progress", "--work-dir", str(work), "--out-dir", str(out)], rollout=fake_rollout) == 0
    assert "2.50 m/s: no feasible trial (4 trials" in capsys.readouterr().out
    assert (work / "library.log").is_file() and (work / "status" / "v2.50.json").is_file()
    assert not fake_library.work_dir.exists() and not fake_library.out_dir.exists()
    assert main(["library", str(path), "--report", "--work-dir", str(work), "--out-dir", str(out)]) == 0
    assert "2.50 m/s: no feasible trial (4 trials" in capsys.readouterr().out


def test_library_plots_show_entries_and_the_paper_gaits(fake_library, tmp_path):
    """The two plots from a fake build's entry and stand-in runs of the paper's gaits."""
    from walktune.experiments.gaits import SPEED_GAITS
    from walktune.batch.runner import RolloutSummary
    from walktune.experiments.speeds import GaitRun, GaitsResult
    from walktune.library.plots import plot_library

    build_library(fake_library, speeds=[0.7], progress=False, rollout=fake_rollout, checks=FakeChecks())
    assert library_rows(fake_library)
    runs = tuple(GaitRun(g, m, RolloutSummary(g.key, "walking" if m == "ideal" or g.key == "normal" else "fell", "",
                                              10.0, {"speed": g.paper["speed"], "cot_positive": 0.2,
                                                     "double_support": 0.15}))
                 for g in SPEED_GAITS for m in ("ideal", "joints"))
    paths = plot_library(fake_library, tmp_path / "plots", gaits=GaitsResult("speeds", 10.0, ("ideal", "joints"), runs))
    assert [p.name for p in paths] == ["cot_vs_speed.png", "double_support_vs_speed.png"]
    assert all(p.read_bytes()[:4] == b"\x89PNG" and p.stat().st_size > 5000 for p in paths)


@pytest.mark.parametrize("text, problem", [
    ('{"speed": 0.7, "status": "exp', "not JSON"),
    ("", "not JSON"),
    ("[1, 2]", "a JSON list, expected an object"),
    ('{"speed": 0.7}', "no 'status'"),
    ('{"speed": 0.7, "status": "exported", "colour": 1}', "unknown key 'colour'"),
])
def test_a_damaged_status_record_is_one_line_naming_the_file_on_report(fake_library, text, problem, capsys):
    """`walktune library FILE --report` on a work folder whose status record
    of a speed was damaged outside walktune: exit 2, one line naming the
    record and saying what to do, no traceback."""
    status = fake_library.work_dir / "status" / "v0.70.json"
    status.parent.mkdir(parents=True)
    status.write_text(text)
    assert main(["library", lib_source(fake_library), "--report"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert f"{status}: a damaged status record" in err and problem in err and "delete it" in err, err


def test_a_status_record_written_by_a_build_reads_back(fake_library, capsys):
    """The check of the records does not refuse what a build writes."""
    build_library(fake_library, speeds=[0.7], progress=False, rollout=fake_rollout, checks=ScriptedChecks(10 ** 6))
    assert main(["library", lib_source(fake_library), "--report"]) == 0
    assert "0.70 m/s: no verified candidate (16 trials" in capsys.readouterr().out
