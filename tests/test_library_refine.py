"""The library's refine stage (walktune.library.refine): the refine: block,
the trust region, and the accept / reject logic on the fake rollout with a
scripted refiner standing in for IPOPT (walktune.testing.refiner)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from test_library import (  # noqa: F401
    REPO,
    FakeChecks,
    _library_data,
    assert_one_line_library_error,
    assert_reproduces,
    fake_library,
    lib_source,
)

from walktune.config import Fields
from walktune.errors import ConfigError
from walktune.library import build_library, load_entry, load_library_spec
from walktune.library.refine import trust_space
from walktune.library.refine_settings import RefineSettings
from walktune.testing.fake import fake_rollout
from walktune.testing.refiner import ScriptedRefiner
from walktune.tuning.results import load_study


@pytest.fixture
def fakelib(fake_library):  # noqa: F811 (the fixture of tests/test_library.py)
    """The small fake library of tests/test_library.py (speeds 0.7 and 0.76)."""
    return fake_library


def _with_refine(lib, refine, per_speed=None):
    """The fake library's file with `refine:` (and per_speed:) set, reloaded."""
    data = yaml.safe_load(Path(lib_source(lib)).read_text())
    data["refine"] = refine
    if per_speed is not None:
        data["per_speed"] = per_speed
    Path(lib_source(lib)).write_text(yaml.safe_dump(data, sort_keys=False))
    return load_library_spec(lib_source(lib))


class LosesRobustness(FakeChecks):
    """FakeChecks, except that the model error fails (3 of 8 draws fall)
    for a stance thigh angle th_l@1 below 69 deg: refined gains that pay
    for their lower cost with robustness."""

    def run(self, gains):
        out = super().run(gains)
        if gains.get("th_l@1") < 69 and out[-1].name == "model_error":
            from walktune.library import CheckResult

            out[-1] = CheckResult("model_error", False, "stopped after 8 of 20 draws: 3 fell (at most 2 allowed), 5 walked",
                                  {"walked": 5, "fell": 3, "run": 8, "draws": 20})
        return out


@pytest.mark.parametrize("refine, message", [
    ({"rounds": 0}, "refine.rounds = 0: must be >= 1"),
    ({"max_iter": 2.5}, "refine.max_iter = 2.5"),
    ({"trust": 1.5}, "refine.trust = 1.5: expected a fraction in \\(0, 1\\)"),
    ({"trust": "big"}, "refine.trust = 'big'"),
    ({"trust_deg": 0}, "refine.trust_deg = 0"),
    ({"space": "some"}, "refine.space = 'some': expected one of study, all"),
    ({"speed_tol": 0.05}, "refine.speed_tol = 0.05: must be <= 0.03"),
    ({"initial": "fig9"}, "refine.initial = 'fig9'"),
    ({"max_time": -1}, "refine.max_time = -1"),
    ({"colour": 1}, "refine.colour"),
    ("yes", "refine = 'yes': expected false, true or a mapping"),
])
def test_bad_refine_blocks_are_one_line_errors(tmp_path, refine, message, capsys):
    data = _library_data()
    data["base_gains"] = str(REPO / "studies" / "speed_library_base.yaml")
    data["refine"] = refine
    assert_one_line_library_error(tmp_path, data, message, capsys)


def test_a_bad_per_speed_refine_names_its_speed(tmp_path):
    data = _library_data()
    data["base_gains"] = str(REPO / "studies" / "speed_library_base.yaml")
    data["per_speed"]["0.9"] = {"refine": {"max_iter": -1}}
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(ConfigError, match="per_speed.0.9.refine.max_iter = -1: must be >= 1"):
        load_library_spec(path)


def test_refine_defaults_and_per_speed_overrides(fakelib):
    assert fakelib.refine is None and fakelib.refine_of(0.7) is None  # absent: off
    lib = _with_refine(fakelib, {"rounds": 3, "trust": 0.1},
                       per_speed={0.7: {"refine": False}, 0.76: {"refine": {"max_iter": 4}}})
    assert lib.refine == RefineSettings(rounds=3, max_iter=10, trust=0.1, trust_deg=3.0, space="study")
    assert lib.refine_of(0.7) is None
    assert lib.refine_of(0.76) == RefineSettings(rounds=3, max_iter=4, trust=0.1)  # over the file's block
    assert _with_refine(fakelib, True).refine == _with_refine(fakelib, {}).refine == RefineSettings()
    assert _with_refine(fakelib, False).refine is None
    assert lib.constraint_max(0.7, "floquet_max") == 0.8 and lib.constraint_max(0.7, "speed") is None


def test_trust_space_narrows_each_gain_around_the_entry_within_the_space():
    from walktune.controller.gains import Gains

    gains = Gains.from_yaml(REPO / "configs" / "gains" / "table2.yaml")
    k, thl, b = gains.get("k_d2@1"), gains.get("th_l@1"), gains.get("b_d2@1")
    space = {"k_d2@1": {"low": 0.9 * k, "high": 10 * k}, "th_l@1": {"low": 0, "high": 170},
             "b_d2@1": {"low": 0, "high": 1e4}}
    box = trust_space(gains, settings=RefineSettings(trust=0.2, trust_deg=3.0), space=space)
    assert box["k_d2@1"] == pytest.approx({"low": 0.9 * k, "high": 1.2 * k})  # the space's low bound is kept
    assert box["th_l@1"] == pytest.approx({"low": thl - 3, "high": thl + 3})  # degrees, not a fraction
    assert box["b_d2@1"] == pytest.approx({"low": 0.8 * b, "high": 1.2 * b})
    # the box is a valid space: for the optimiser's --space FILE (walktune.optimize.selection)
    from walktune.tuning.space import load_space

    assert load_space(Fields(box, "box", "space"), gains).names == ("k_d2@1", "th_l@1", "b_d2@1")


@pytest.mark.parametrize("values, checks, failed, why", [
    ({"th_l@1": 72.0}, FakeChecks, "cost", "against the entry's"),                        # dearer
    ({"k_d2@1": 690.0}, FakeChecks, "starts", "fig6 walking 0.624 m/s"),                   # cheaper, too slow
    ({"th_l@1": 68.0}, LosesRobustness, "model_error", "stopped after 8 of 20 draws"),    # cheaper, less robust
    (None, FakeChecks, None, "not refined: the optimiser verified nothing"),
])
@pytest.mark.slow  # about 1.4 s in the fast tier's measured run
def test_refined_gains_that_fail_a_check_leave_the_entry_as_found(fakelib, values, checks, failed, why):
    lib = _with_refine(fakelib, {"rounds": 2, "max_iter": 5})
    refiner = ScriptedRefiner(lambda g: values)
    [out] = build_library(lib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=checks(), refiner=refiner)
    assert out.status == "exported" and len(refiner.calls) == 1
    gains, meta = load_entry(out.entry)
    trial = load_study(lib.study_name(0.7), lib.storage).trials[out.candidates[-1]["trial"]]
    assert all(gains.get(k) == pytest.approx(v) for k, v in trial.params.items())   # the study's gains
    assert gains.get("th_l@1") == pytest.approx(trial.params["th_l@1"]) != 68.0
    record = meta["refine"]
    assert record["accepted"] is False and why in record["reason"] and why in out.refine
    if failed is not None:
        assert record["reason"].startswith(f"rejected: {failed}: ")
        assert [c["name"] for c in record["checks"]][-1] == failed and not record["checks"][-1]["passed"]
    header = Path(out.entry).read_text().split("\n# made by: ")[0]
    assert "# refine (2 rounds x 5 IPOPT iterations, 3 gains (study)" in header and why in header
    assert [c["name"] for c in meta["checks"]] == ["starts", "pushes", "model_error"]  # the entry's own checks
    assert_reproduces(Path(out.entry), rollout=fake_rollout)


def test_refined_gains_that_pass_every_check_replace_the_entry_and_resume(fakelib):
    # first a build without refine: the entry as the study found it
    [plain] = build_library(fakelib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=FakeChecks())
    before, meta0 = load_entry(plain.entry)
    lib = _with_refine(fakelib, {"rounds": 2, "max_iter": 5, "trust": 0.25})
    refiner = ScriptedRefiner(lambda g: {"th_l@1": 68.0})  # nearer the fake's best 68 deg: cheaper, as robust
    checks = FakeChecks()
    [out] = build_library(lib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=checks, refiner=refiner,
                          command="walktune library X")
    # the existing entry went through the stage: the optimiser at the entry's speed, band, starts and trust region
    [call] = refiner.calls
    assert call["speed"] == 0.7 and call["speed_tol"] == lib.speed_tol and call["initial"] == "fig4"
    assert call["verify_initials"] == ["fig5", "fig6"] and call["gains"].get("th_l@1") == before.get("th_l@1")
    box = yaml.safe_load(Path(call["space_file"]).read_text())["space"]
    assert set(box) == set(lib.template["space"])  # the library's space, each gain in its trust region
    assert box["k_d2@1"] == pytest.approx({"low": max(500, 0.75 * before.get("k_d2@1")),
                                           "high": min(1000, 1.25 * before.get("k_d2@1"))})
    assert box["th_l@1"] == pytest.approx({"low": before.get("th_l@1") - 3, "high": min(76, before.get("th_l@1") + 3)})
    gains, meta = load_entry(out.entry)
    assert gains.get("th_l@1") == pytest.approx(68.0) and meta["refine"]["accepted"] is True
    assert meta["figures"]["cot_positive"] < meta0["figures"]["cot_positive"]
    assert meta["command"] == meta0["command"]  # made by the build; refined by this one
    assert meta["refine"]["library_command"] == "walktune library X"
    start = lib.work_dir / "refined" / "v0.70.start.yaml"  # the entry before the stage, the command's --gains
    assert meta["refine"]["command"].startswith(f"walktune optimize --gains {start} --initial fig4")
    assert load_entry(start)[0].get("th_l@1") == before.get("th_l@1")
    assert "accepted: every check passed and cot_positive" in Path(out.entry).read_text()
    names = [c["name"] for c in meta["checks"]]
    assert names[0] == "starts" and names[-2:] == ["pushes", "model_error"] and "cost" not in names
    assert_reproduces(Path(out.entry), rollout=fake_rollout)  # the header's figures are the refined gains'
    # resumed: refined with these settings, so neither the optimiser nor a check runs again
    calls = checks.calls
    [again] = build_library(lib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=checks, refiner=refiner)
    assert again.status == "already exported" and not again.refine
    assert len(refiner.calls) == 1 and checks.calls == calls and load_entry(out.entry)[0].get("th_l@1") == 68.0


class Interrupted(FakeChecks):
    def run(self, gains):
        if gains.get("th_l@1") == 68.5:  # the refined gains' checks: stopped as by Ctrl-C
            raise KeyboardInterrupt
        return super().run(gains)


def test_an_interrupted_refine_stage_resumes_from_its_record(fakelib):
    lib = _with_refine(fakelib, {"rounds": 1})
    refiner = ScriptedRefiner(lambda g: {"th_l@1": 68.5})
    with pytest.raises(KeyboardInterrupt):
        build_library(lib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=Interrupted(), refiner=refiner)
    record = json.loads((lib.work_dir / "refined" / "v0.70.json").read_text())
    assert record["refiner"]["values"] == {"th_l@1": 68.5} and "accepted" not in record
    # the entry on disk is the study's, verified, not yet refined
    assert "refine" not in load_entry(lib.out_dir / "v0.70.yaml")[1]

    def never(_gains):
        raise AssertionError("the recorded refinement is run again")

    [out] = build_library(lib, speeds=[0.7], progress=False, rollout=fake_rollout, checks=FakeChecks(),
                          refiner=ScriptedRefiner(never))
    assert out.status == "already exported" and out.refine.startswith("accepted")
    assert load_entry(out.entry)[0].get("th_l@1") == 68.5
