"""Storage faults end in one line, never a traceback: a storage folder that
does not exist, a full disk (a real tmpfs), a read-only filesystem (a real
read-only bind mount), and journal records the reader would reject. Every
command runs as a real `walktune` process on the fake rollout
(`walktune.testing.cli`)."""
from __future__ import annotations

import subprocess
import sys

import pytest
import yaml

from walktune.config import repo_configs_dir
from walktune.testing.processes import CLI

TABLE2 = repo_configs_dir() / "gains" / "table2.yaml"


def _study(folder, name="flt", storage=None, n_trials=3):
    data = yaml.safe_load((repo_configs_dir().parent / "studies" / "quickstart.yaml").read_text())
    data.update(name=name, base_gains=str(TABLE2), n_trials=n_trials, scenarios=[{"initial": "fig4", "duration": 6}])
    data["sampler"] = {"name": "random"}
    if storage is not None:
        data["storage"] = storage
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _run(argv, cwd, timeout=180):
    env = {k: v for k, v in __import__("os").environ.items() if k != "WALKTUNE_STORAGE"}
    return subprocess.run([sys.executable, "-c", CLI, *map(str, argv)], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd, env=env)


def _one_error_line(run, *, status=2):
    err = run.stderr.strip()
    assert run.returncode == status, (run.returncode, run.stdout, run.stderr)
    assert "Traceback" not in err and "\n" not in err and err.startswith("walktune: error:"), err
    return err


# ---- a storage folder that does not exist ---------------------------------------------


@pytest.mark.parametrize("storage, workers", [
    (None, 1),  # the default, results/studies.log
    ("results/library/pareto.log", 1),  # as studies/pareto_cot_floquet.yaml names it
    ("results/library/pareto.log", 2),
    ("sqlite:///results/db/studies.db", 1),
])
def test_tune_makes_a_missing_storage_folder_and_says_so(tmp_path, storage, workers):
    empty = tmp_path / "empty"  # outside the checkout, nothing in it
    empty.mkdir()
    study = _study(tmp_path, storage=storage)
    run = _run(["tune", study, "--no-progress", "--workers", workers], empty)
    assert run.returncode == 0, run.stderr
    assert "3 complete trials" in run.stdout
    path = (storage or "results/studies.log").removeprefix("sqlite:///")
    folder = path.rsplit("/", 1)[0]
    made = [line for line in run.stderr.splitlines() if "made the folder" in line]
    assert made == [f"made the folder {folder} for the storage {storage or 'results/studies.log'}"], run.stderr
    assert "Traceback" not in run.stderr and (empty / path).is_file()
    # the next run finds the folder: nothing more to say
    run = _run(["tune", study, "--no-progress", "--n-trials", "4"], empty)
    assert run.returncode == 0 and "made the folder" not in run.stderr, run.stderr
    assert _run(["studies"] + (["--storage", storage] if storage else []), empty).returncode == 0


def test_readers_of_a_missing_storage_give_one_line_and_create_nothing(tmp_path):
    for storage in ("nowhere/studies.log", "sqlite:///nowhere/studies.db"):
        for argv in (["studies", "--storage", storage], ["best", "flt", "--storage", storage],
                     ["export", "flt", "--storage", storage, "-o", "o.yaml"], ["storage", "check", storage]):
            err = _one_error_line(_run(argv, tmp_path))
            assert f"'{storage}': no such storage" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []
