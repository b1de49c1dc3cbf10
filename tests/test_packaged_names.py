"""Packaged gain sets and studies by name, wherever a file is taken, and `walktune init DIR`.

The tuning runs use the fake rollout (walktune.testing.fake): what is
checked here is which files are found, not the physics.
"""
from __future__ import annotations

from pathlib import Path

import functools
import json

import pytest
import yaml

from walktune.cli import main as walktune_main
from walktune.config import data_file, packaged_gain_names, resolve_gains_path
from walktune.config.starter import QUICKSTART_COMMAND, starter_files
from walktune.controller.gains import Gains
from walktune.testing.fake import fake_rollout
from walktune.tuning.spec import load_study_spec

_KNOWN = ", ".join(packaged_gain_names())
#: the CLI with the fake rollout injected (`walktune.cli.main(argv, rollout=...)`)
main = functools.partial(walktune_main, rollout=fake_rollout)


@pytest.fixture(autouse=True)
def outside(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # outside the checkout: no configs/ or studies/ here


def _study(tmp_path, **changes):
    data = yaml.safe_load(data_file("studies", "quickstart.yaml").read_text())
    data.update(name="named", n_trials=2, scenarios=[{"initial": "fig4", "duration": 2}], **changes)
    data["sampler"] = {"name": "tpe", "n_startup_trials": 2}
    path = tmp_path / "mine" / "named.yaml"
    path.parent.mkdir(exist_ok=True)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    return err


def test_a_study_names_its_base_gains(tmp_path):
    spec = load_study_spec(_study(tmp_path, base_gains="tuned_efficient"))
    assert spec.base_gains_path == str(data_file("gains", "tuned_efficient.yaml"))
    assert spec.base_gains == Gains.from_yaml(data_file("gains", "tuned_efficient.yaml"))
    spec = load_study_spec(_study(tmp_path, base_gains="v0.81"))
    assert spec.base_gains_path == str(data_file("gains", "speeds", "v0.81.yaml"))
    (tmp_path / "mine" / "own.yaml").write_bytes(data_file("gains", "table3.yaml").read_bytes())
    own = load_study_spec(_study(tmp_path, base_gains="own.yaml"))  # a file beside the study file wins
    assert own.base_gains_path == str(tmp_path / "mine" / "own.yaml")


def test_an_unknown_base_gains_name_is_one_line_listing_the_names(tmp_path, capsys):
    path = _study(tmp_path, base_gains="tabel2")
    assert main(["tune", str(path), "--storage", str(tmp_path / "s.log"), "--no-progress"]) == 2
    assert _one_line_error(capsys) == (f"walktune: error: {path}: base_gains 'tabel2': no such file, and not a"
                                       f" packaged gain set ({_KNOWN}); did you mean table2?")
    assert not (tmp_path / "s.log").exists()


def test_tune_takes_a_packaged_study_and_compare_with_a_packaged_set(tmp_path, capsys):
    log = str(tmp_path / "s.log")
    assert main(["tune", "quickstart", "--n-trials", "2", "--storage", log, "--no-progress"]) == 0
    assert "study quickstart" in capsys.readouterr().out
    out = tmp_path / "t0.yaml"
    assert main(["export", "quickstart", "--storage", log, "--trial", "0", "-o", str(out)]) == 0
    assert Gains.load_with_provenance(out)[1]["base_gains"] == str(data_file("gains", "tuned_efficient.yaml"))
    capsys.readouterr()
    # --compare-with by name (a study whose fake trials are feasible: no constraints)
    assert main(["tune", str(_study(tmp_path, constraints={})), "--storage", log, "--no-progress",
                 "--compare-with", "table2", "--compare-with", "v0.81"]) == 0
    header = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("scenario"))
    assert header.split()[-2:] == ["table2", "v0.81"]


@pytest.mark.parametrize("argv, expected", [
    (["tune", "quickstrat"], "STUDY 'quickstrat': no such file, and not a packaged study (efficient_walking,"),
    (["tune", "quickstart", "--compare-with", "tabel2"],
     f"--compare-with 'tabel2': no such file, and not a packaged gain set ({_KNOWN})"),
    (["compare", "table2", "v0.8"], f"GAINS 'v0.8': no such file, and not a packaged gain set ({_KNOWN})"),
    (["simulate", "--gains", "v0.8"], f"--gains 'v0.8': no such file, and not a packaged gain set ({_KNOWN})"),
])
def test_unknown_names_are_one_line_listing_the_known_ones(tmp_path, capsys, argv, expected):
    assert main([*argv, "--storage", str(tmp_path / "s.log")] if argv[0] == "tune" else argv) == 2
    assert _one_line_error(capsys).startswith(f"walktune: error: {expected}")
    assert not (tmp_path / "s.log").exists()


def test_compare_takes_packaged_names(capsys):
    assert main(["compare", "table2", "v0.81", "tuned_efficient", "--scenarios", "fig4", "--duration", "2",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [g["label"] for g in data["gain_sets"]] == ["table2", "v0.81", "tuned_efficient"]


def test_the_library_file_names_its_base_gains(tmp_path):
    from walktune.library import load_library_spec

    raw = yaml.safe_load(data_file("studies", "speed_library.yaml").read_text())
    raw["base_gains"] = "tuned_efficient"
    raw["per_speed"][0.81]["base_gains"] = "v0.81"
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    lib = load_library_spec(path)
    assert lib.template["base_gains"] == str(data_file("gains", "tuned_efficient.yaml"))
    assert lib.base_gains_of(0.81) == str(data_file("gains", "speeds", "v0.81.yaml"))


def test_init_writes_the_starter_folder(tmp_path, capsys, monkeypatch):
    assert main(["init", "walker"]) == 0
    lines = capsys.readouterr().out.splitlines()
    files = starter_files()
    studies = sum(name.startswith("studies/") for name in files)
    configs = sum(name.startswith("configs/") for name in files)
    assert studies == len(list((Path(__file__).resolve().parents[1] / "studies").glob("*.yaml")))  # every study file
    assert lines == [f"wrote walker: {studies} study files in studies/, {configs} config files in configs/",
                     f"next: cd walker && {QUICKSTART_COMMAND}"]
    assert {"studies/quickstart.yaml", "configs/gains/table2.yaml", "configs/gains/speeds/v0.81.yaml",
            "configs/gains/speeds_robot/v0.81.yaml", "configs/initial_states.yaml", "configs/biped.yaml"} <= set(files)
    written = sorted(p.relative_to(tmp_path / "walker").as_posix() for p in (tmp_path / "walker").rglob("*")
                     if p.is_file())
    assert written == sorted(files)
    for name, source in files.items():
        assert (tmp_path / "walker" / name).read_bytes() == source.read_bytes(), name
    assert sorted(p.name for p in tmp_path.iterdir()) == ["walker"]  # no temporary folder left behind
    # the printed next command runs there, on the real rollout (its study names its gains by name; its paths
    # are the folder's): two trials of the quickstart, the first of which walks from all three starts
    monkeypatch.chdir(tmp_path / "walker")
    (tmp_path / "walker" / "results").mkdir()  # the default storage's folder (until `tune` makes it itself)
    assert walktune_main(QUICKSTART_COMMAND.split()[1:] + ["--n-trials", "2", "--no-progress"]) == 0
    assert (tmp_path / "walker" / "results" / "quickstart" / "best_gains.yaml").is_file()


def test_init_refuses_a_folder_that_is_not_empty_or_a_file(tmp_path, capsys):
    (tmp_path / "used").mkdir()
    (tmp_path / "used" / "notes.txt").write_text("mine\n")
    assert main(["init", "used"]) == 2
    assert _one_line_error(capsys) == "walktune: error: used: the folder is not empty; give a new or empty folder"
    assert sorted(p.name for p in (tmp_path / "used").iterdir()) == ["notes.txt"]
    (tmp_path / "afile").write_text("x\n")
    assert main(["init", "afile"]) == 2
    assert _one_line_error(capsys) == "walktune: error: afile: exists and is not a folder"
    (tmp_path / "empty").mkdir()
    assert main(["init", "empty"]) == 0  # an empty folder is fine
    assert (tmp_path / "empty" / "studies" / "quickstart.yaml").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "empty", "used"]


def test_the_default_gains_are_the_library_entry_at_081():
    assert resolve_gains_path(None) == data_file("gains", "speeds", "v0.81.yaml")
