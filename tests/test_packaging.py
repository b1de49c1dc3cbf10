"""The packaged defaults (walktune/data) and a non-editable install that finds them."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from walktune.config import (
    DEFAULT_GAINS,
    REPO_COPIES,
    data_file,
    gains_path,
    load_initial_states,
    packaged_gain_names,
    packaged_study_names,
    resolve_gains_path,
    resolve_study_path,
)
from walktune.codegen.toolchain import DRIVER_SOURCES
from walktune.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]


def _files(folder: Path) -> dict[str, bytes]:
    """The YAML files under folder (any depth), by their relative path."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*.yaml"))}


def _mirrored() -> dict[str, tuple[Path, Path]]:
    """{package-relative name: (packaged file, repository copy)} of every file REPO_COPIES mirrors, and the
    repository files under a mirrored folder that have no packaged twin (packaged file None)."""
    out: dict[str, tuple[Path | None, Path]] = {}
    package = data_file().parent
    for packaged, repo in REPO_COPIES:
        src, dst = package / packaged, ROOT / repo
        if src.is_file() or dst.is_file():
            out[packaged] = (src, dst)
            continue
        for name in sorted(set(_files(src)) | set(_files(dst))):
            out[f"{packaged}/{name}"] = (src / name, dst / name)
    return out


def test_repository_copies_are_the_package_data():
    """configs/ and studies/ (what users read, copy and the README names) and walktune/data (what the code
    reads) are the same files, byte for byte: one is never edited without the other."""
    pairs = _mirrored()
    assert {"data/biped.yaml", "data/initial_states.yaml", "data/gains/table2.yaml", "data/gains/speeds/v0.81.yaml",
            "data/studies/quickstart.yaml", "data/studies/efficient_walking_cmaes.yaml"} <= set(pairs)
    assert len([n for n in pairs if n.startswith("data/gains/speeds/")]) == 8
    assert len([n for n in pairs if n.startswith("data/studies/")]) == len(list((ROOT / "studies").glob("*.yaml")))
    for name, (packaged, repo) in pairs.items():
        rel = repo.relative_to(ROOT)
        assert packaged.is_file(), f"{rel} has no packaged copy: cp {rel} src/walktune/{name}"
        assert repo.is_file(), f"src/walktune/{name} has no repository copy: cp src/walktune/{name} {rel}"
        assert packaged.read_bytes() == repo.read_bytes(), (
            f"{rel} differs from src/walktune/{name}: edit one, then copy it over the other")


def test_package_data_is_declared_in_pyproject():
    import tomllib  # Python >= 3.11, as pyproject.toml requires

    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["walktune"]
    data = ROOT / "src" / "walktune"
    declared = {p.relative_to(data).as_posix() for pattern in patterns for p in data.glob(pattern)}
    # the data files, and the hand-written C the kernels compile (walktune/codegen/driver.c with the pieces
    # it includes, and the exact derivatives' tangent loops)
    c_sources = {p.relative_to(data).as_posix() for ext in ("*.c", "*.h") for p in data.rglob(ext)}
    assert c_sources == {"codegen/driver.c", "codegen/driver_core.h", "codegen/driver_locate.h", "codegen/driver_loop.h",
                         "codegen/driver_fixed.c", "codegen/driver_sampled.c", "codegen/driver_hold.c", "stability/sensitivity/tangent.c"}
    assert {p.relative_to(data).as_posix() for p in DRIVER_SOURCES} <= c_sources
    assert declared == {f"data/{name}" for name in _files(data_file())} | c_sources


@pytest.mark.parametrize("flavour", [[], ["-DWT_FIXED"], ["-DWT_HELD", "-DWT_FIXED"]])
def test_the_declared_driver_files_compile_alone(tmp_path, flavour):
    """The driver's C as a package install lays it out (only the files pyproject.toml declares, in a
    folder of their own): the compiler finds its pieces beside driver.c with no -I for them, for the
    generic, fixed-step and sampled flavours (`walktune.codegen.background.sources`' flags; -fsyntax-only)."""
    import tomllib

    from walktune.codegen.driver_io import DRIVER_IO_HEADER
    from walktune.codegen.toolchain import DRIVER_IO_H, check_compiler

    patterns = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]["walktune"]
    data = ROOT / "src" / "walktune"
    installed = tmp_path / "site" / "walktune"
    for path in (p for pattern in patterns if pattern.startswith("codegen/") for p in data.glob(pattern)):
        (installed / path.relative_to(data)).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(path, installed / path.relative_to(data))
    generated = tmp_path / "generated"  # the kernels' folder, where `generate` writes the driver's header
    generated.mkdir()
    (generated / DRIVER_IO_H).write_text(DRIVER_IO_HEADER)
    done = subprocess.run([*check_compiler().split(), "-fsyntax-only", "-Wall", "-Werror", "-DWT_V=held", *flavour,
                           f"-I{generated}", str(installed / "codegen" / "driver.c")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_packaged_biped_is_table_one():
    """The packaged biped file gives the same parameters as the code's Table I defaults."""
    from walktune.model.params import BipedParams

    assert BipedParams.from_yaml(data_file("biped.yaml")) == BipedParams()


_GAIN_NAMES = ("optimized_ideal, optimized_joints, robot_v0.81, table2, table2_fast, table2_slow, table3,"
               " tuned_efficient, v0.60, v0.70, v0.80, v0.81, v0.90, v1.00, v1.10, v1.20")


def test_defaults_are_read_from_the_package():
    assert DEFAULT_GAINS == "v0.81"
    assert resolve_gains_path(None) == gains_path(DEFAULT_GAINS) == data_file("gains", "speeds", "v0.81.yaml")
    assert list(load_initial_states()) == ["fig4", "fig5", "fig6"]
    assert ", ".join(packaged_gain_names()) == _GAIN_NAMES
    assert {"quickstart", "efficient_walking", "efficient_walking_cmaes", "pareto_cot_floquet"} <= set(
        packaged_study_names())


def test_bare_gain_names(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert resolve_gains_path("table3") == data_file("gains", "table3.yaml")
    assert resolve_gains_path("v0.81") == data_file("gains", "speeds", "v0.81.yaml")
    assert resolve_gains_path("robot_v0.81") == data_file("gains", "speeds_robot", "v0.81.yaml")  # robot_ + its stem
    assert resolve_gains_path("configs/gains/x.yaml") == Path("configs/gains/x.yaml")  # a path: itself
    assert resolve_gains_path("mine.yaml") == Path("mine.yaml")
    (tmp_path / "table3").write_text("th_b: 1\n")  # a file of that name here wins
    assert resolve_gains_path("table3") == Path("table3")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "table2").write_text("th_b: 1\n")  # ... and in the folder relative paths are read from
    assert resolve_gains_path("table2", folder=tmp_path / "sub") == tmp_path / "sub" / "table2"
    assert resolve_gains_path("table2", folder=tmp_path) == data_file("gains", "table2.yaml")
    with pytest.raises(ConfigError, match=rf"^--gains 'tabel2': no such file, and not a packaged gain set "
                                          rf"\({_GAIN_NAMES}\); did you mean table2\?$"):
        resolve_gains_path("tabel2")
    assert resolve_study_path("quickstart") == data_file("studies", "quickstart.yaml")
    with pytest.raises(ConfigError, match=r"^STUDY 'quickstrat': no such file, and not a packaged study "
                                          r"\(efficient_walking, efficient_walking_cmaes, .*quickstart.*\); did you mean"
                                          r" quickstart\?$"):
        resolve_study_path("quickstrat")


def test_cli_takes_a_bare_gain_name(tmp_path, monkeypatch, capsys):
    from walktune.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--gains", "table2", "--initial", "fig4", "--duration", "0.3", "--json"]) == 0
    by_name = json.loads(capsys.readouterr().out)
    monkeypatch.chdir(ROOT)
    assert main(["simulate", "--gains", "configs/gains/table2.yaml", "--duration", "0.3", "--json"]) == 0
    by_path = json.loads(capsys.readouterr().out)
    by_name.pop("wall_time"), by_path.pop("wall_time")
    assert by_name == by_path and by_name["t_end"] == 0.3
    assert main(["simulate", "--gains", "tabel2", "--duration", "0.3"]) == 2
    assert capsys.readouterr().err.startswith("walktune: error: --gains 'tabel2': no such file")


def _kernel_cache() -> str:
    from walktune.codegen.cache import cache_dir

    return str(cache_dir())


def _venv_that_sees_this_interpreters_packages(venv: Path, run) -> Path:
    """A fresh venv whose Python also finds the packages of the interpreter running the tests (casadi,
    numpy, optuna, ...): a .pth file in the venv's site-packages lists `site.getsitepackages()` of this
    interpreter. `--system-site-packages` would not do: from inside a venv it gives the base Python's
    packages, not the venv's. Those folders come after the venv's own, and their .pth files are not
    processed, so an editable walktune there is not seen. Returns the venv's python."""
    import site

    run(sys.executable, "-m", "venv", str(venv), cwd=venv.parent)
    py = venv / "bin" / "python"
    purelib = run(str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])", cwd=venv.parent).strip()
    outer = [*site.getsitepackages()] + ([site.getusersitepackages()] if site.ENABLE_USER_SITE else [])
    (Path(purelib) / "walktune_test_outer_site.pth").write_text("".join(f"{d}\n" for d in outer if Path(d).is_dir()))
    return py


@pytest.mark.slow  # about 60 s on a quiet machine (the quickstart, a compare, a verdict); pip fetches setuptools
def test_wheel_installs_and_runs_from_another_folder(tmp_path):
    """Build the wheel, install it (no deps) into a fresh venv that sees this interpreter's casadi and numpy
    (in a venv or not), and, from folders that are not the checkout, use it as a new user would: simulate
    with a packaged gain set by name (nothing written there); then `walktune init`, the quickstart (2 trials),
    `export --check`, `compare table2 v0.81`, `simulate` with no options (it walks) and `animate`."""
    src = tmp_path / "src_copy"  # build from a copy: the checkout gets no build/ or egg-info
    shutil.copytree(ROOT / "src", src / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env["WALKTUNE_CACHE"] = _kernel_cache()  # the compiled kernels are keyed by the model: no recompile

    def run(*cmd, cwd):
        done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, f"{cmd}: {done.stdout}\n{done.stderr}"
        return done.stdout

    wheels = tmp_path / "wheels"
    run(sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(wheels), str(src), cwd=tmp_path)
    (wheel,) = wheels.glob("walktune-*.whl")
    from walktune.version import __version__

    assert wheel.name.startswith(f"walktune-{__version__}-"), wheel.name  # pyproject reads walktune.version
    venv = tmp_path / "venv"
    py = _venv_that_sees_this_interpreters_packages(venv, run)
    run(str(py), "-m", "pip", "install", "--no-deps", "-q", str(wheel), cwd=tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = run(str(py), "-c", "import walktune; print(walktune.__file__)", cwd=elsewhere).strip()
    assert Path(where).is_relative_to(venv), where  # the wheel, not the editable checkout
    import casadi  # the venv's dependencies are this interpreter's (in a venv: that venv's, not the base Python's)

    assert run(str(py), "-c", "import casadi; print(casadi.__file__)", cwd=elsewhere).strip() == casadi.__file__
    walktune = str(venv / "bin" / "walktune")
    assert run(walktune, "--version", cwd=elsewhere) == f"walktune {__version__}\n"
    out = run(walktune, "simulate", "--gains", "table2", "--initial", "fig4", "--duration", "1", "--json",
              cwd=elsewhere)
    metrics = json.loads(out)
    assert metrics["t_end"] == 1.0 and metrics["status"] == "walking", metrics
    assert sorted(p.name for p in elsewhere.iterdir()) == []  # nothing written where it ran

    # first use: a starter folder, the quickstart, its export checked, a comparison, the default walk, a GIF
    out = run(walktune, "init", "walker", cwd=elsewhere)
    assert out.splitlines()[-1].startswith("next: cd walker && walktune tune studies/quickstart.yaml")
    here = elsewhere / "walker"
    (here / "results").mkdir()  # the default storage's folder (until `tune` makes missing folders itself)
    out = run(walktune, *out.splitlines()[-1].split("&& ", 1)[1].split()[1:], "--n-trials", "2", "--no-progress",
              cwd=here)
    assert "wrote results/quickstart/best_gains.yaml" in out
    assert "verdict: walks 10 s from fig4, fig5, fig6 in joints" in out, out
    out = run(walktune, "export", "quickstart", "-o", "results/again.yaml", "--check", cwd=here)
    assert "check: re-simulating the file with the kernels that scored the trial reproduces the trial's scores exactly" in out, out
    data = json.loads(run(walktune, "compare", "table2", "v0.81", "--duration", "4", "--json", cwd=here))
    assert [g["label"] for g in data["gain_sets"]] == ["table2", "v0.81"]
    metrics = json.loads(run(walktune, "simulate", "--json", cwd=here))
    assert metrics["status"] == "walking" and metrics["t_end"] == 10.0, metrics
    run(walktune, "animate", "--duration", "1", "--out", "results/walk.gif", cwd=here)
    assert (here / "results" / "walk.gif").stat().st_size > 1000
