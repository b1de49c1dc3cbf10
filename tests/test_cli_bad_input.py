"""Bad input on every `walktune` subcommand, each run as a real process: a missing file, a malformed YAML
file, a zero, negative or NaN number where a positive one is needed, an unknown name with a near miss,
an output path in a read-only folder or under a regular file. Each must end with exit status 2 and
exactly one line on stderr that names the option (or file) and the value, no traceback, nothing on
stdout, and no file left behind (the working folder, the storage and the read-only folder as they were).
Every case fails before any simulation (about 1 s each, the interpreter's start-up). And a reader that
left (`walktune studies | head`) ends the command with exit status 141 and no traceback.

Outputs in a folder that does not exist yet are not bad input: walktune makes the folder (as `mkdir -p`
would), so the missing-folder case here is a folder that cannot exist (its parent is a regular file).
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from walktune.config import repo_configs_dir

LIBRARY = str(repo_configs_dir().parent / "studies" / "speed_library.yaml")

# (argv, the texts the one error line must hold; "{ro}" a read-only folder, "{file}" a regular file used
# as a folder, "{bad}" a malformed YAML file, "{missing}" a file that does not exist, "{log}" a journal
# holding the study quickstart)
CASES: list[tuple[list[str], list[str]]] = [
    (["init", "{ro}/new"], ["{ro}/new", "cannot write"]),
    (["init", "{file}"], ["{file}", "not a folder"]),
    (["simulate", "--gains", "{missing}"], ["{missing}", "file not found"]),
    (["simulate", "--gains", "{bad}"], ["{bad}", "malformed YAML at line 2"]),
    (["simulate", "--gains", "tabel2"], ["--gains 'tabel2'", "did you mean table2?"]),
    (["simulate", "--initial", "fig44"], ["--initial 'fig44'", "did you mean fig4?"]),
    (["simulate", "--duration", "nan"], ["--duration", "'nan'", "finite"]),
    (["simulate", "--dt", "0"], ["--dt", "'0'", "> 0"]),
    (["simulate", "--robot", "human_scal"], ["robot 'human_scal'", "did you mean human_scale?"]),
    (["simulate", "--csv", "{ro}/x.csv"], ["--csv {ro}/x.csv", "cannot write there"]),
    (["simulate", "--plot", "{file}/x.png"], ["--plot {file}/x.png", "cannot write there"]),
    (["animate", "--out", "{ro}/x.gif"], ["--out {ro}/x.gif", "cannot write there"]),
    (["animate", "--out", "x.gif", "--fps", "0"], ["--fps", "'0'", ">= 1"]),
    (["tune", "{bad}"], ["{bad}", "malformed YAML"]),
    (["tune", "quickstrat"], ["STUDY 'quickstrat'", "did you mean quickstart?"]),
    (["tune", "quickstart", "--n-trials", "0"], ["--n-trials", "'0'", ">= 1"]),
    (["tune", "quickstart", "--timeout", "nan"], ["--timeout", "'nan'", "finite"]),
    (["tune", "quickstart", "--storage", "{ro}/s.log"], ["--storage = '{ro}/s.log'", "cannot write there"]),
    (["tune", "quickstart", "--storage", "{log}", "--export", "{ro}/x.yaml"], ["--export {ro}/x.yaml",
                                                                               "cannot write there"]),
    (["studies", "--storage", "no_such.log"], ["--storage = 'no_such.log'", "no such storage"]),
    (["studies", "--storage", "{log}", "--only", "quickstrat"], ["--only quickstrat", "did you mean quickstart?"]),
    (["studies", "--storage", "{log}", "--plot", "{ro}/x.png"], ["--plot {ro}/x.png", "cannot write there"]),
    (["best", "quickstrat", "--storage", "{log}"], ["STUDY = 'quickstrat'", "did you mean quickstart?"]),
    (["best", "{missing}"], ["{missing}", "file not found"]),
    (["export", "quickstart", "--storage", "{log}", "--trial", "0", "-o", "{ro}/x.yaml"],
     ["-o {ro}/x.yaml", "cannot write there"]),
    (["export", "quickstart", "--storage", "{log}", "--trial", "99", "-o", "x.yaml"], ["--trial = 99", "no trial 99"]),
    (["compare", "{bad}"], ["{bad}", "malformed YAML"]),
    (["compare", "table2", "--target-speed", "-1"], ["--target-speed", "'-1'", "> 0"]),
    (["compare", "table2", "--scenarios", "fig44"], ["--scenarios 'fig44'", "did you mean fig4?"]),
    (["reproduce", "--only", "speedz"], ["--only speedz", "did you mean speeds?"]),
    (["reproduce", "--modes", "joint"], ["--modes joint", "did you mean joints?"]),
    (["reproduce", "--out", "{ro}/r"], ["--out {ro}/r", "cannot write there"]),
    (["push", "--force", "nan"], ["--force", "'nan'", "finite"]),
    (["push", "--gains", "{bad}"], ["{bad}", "malformed YAML"]),
    (["push", "--sim-duration", "0"], ["--sim-duration", "'0'", "> 0"]),
    (["uncertainty", "--sigma", "-1"], ["--sigma", "'-1'", ">= 0"]),
    (["uncertainty", "--gains", "{missing}"], ["{missing}", "file not found"]),
    (["robustness", "--episodes", "0"], ["--episodes", "'0'", ">= 1"]),
    (["robustness", "--robot", "human_scal"], ["--robot 'human_scal'", "did you mean human_scale?"]),
    (["robustness", "--out", "{ro}/r"], ["--out {ro}/r", "cannot write there"]),
    (["sweep", "--grid", "k_d1=1:0:0.1"], ["--grid 'k_d1=1:0:0.1'", "step > 0"]),
    (["sweep", "--sim-duration", "nan"], ["--sim-duration", "'nan'", "finite"]),
    (["stability", "--basin-radius", "nan"], ["--basin-radius nan", "positive"]),
    (["stability", "--gains", "tabel2"], ["--gains 'tabel2'", "did you mean table2?"]),
    (["stability", "--out", "{ro}/s"], ["--out {ro}/s", "cannot write there"]),
    (["storage", "init", "{ro}/s.log"], ["URL = '{ro}/s.log'", "cannot write there"]),
    (["storage", "check", "no_such.log"], ["URL = 'no_such.log'", "no such storage"]),
    (["optimize", "--out", "{ro}/x.yaml"], ["--out {ro}/x.yaml", "cannot write there"]),
    (["optimize", "--out", "x.yaml", "--speed", "-1"], ["--speed", "'-1'", "> 0"]),
    (["optimize", "--out", "x.yaml", "--initial", "fig44"], ["--initial fig44", "did you mean fig4?"]),
    (["optimize", "--out", "x.yaml", "--space", "{bad}"], ["{bad}", "malformed YAML"]),
    (["pareto", "quickstart", "--storage", "{log}", "--out", "{ro}/x.png"], ["--out {ro}/x.png", "cannot write there"]),
    (["pareto", "quickstart", "--out", "x.png", "--mark", "a"], ["--mark", "'a'", "LABEL=GAINS.yaml"]),
    (["library", "{missing}"], ["{missing}", "file not found"]),
    (["library", LIBRARY, "--speeds", "0.33"], ["--speeds = 0.33", "not a speed of"]),
    (["library", LIBRARY, "--plot", "{ro}/p"], ["--plot {ro}/p", "cannot write there"]),
    (["library", LIBRARY, "--out-dir", "{ro}/l", "--speeds", "0.81"], ["--out-dir {ro}/l", "cannot write there"]),
    (["report", "quickstart", "--storage", "{log}", "--out", "{ro}/r"], ["--out {ro}/r", "cannot write there"]),
    (["report", "quickstart", "--out", "r", "--max-trials", "0"], ["--max-trials", "'0'", ">= 1"]),
    (["cache", "clr"], ["'clr'", "did you mean clear?"]),
]


def _run(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", "import sys; from walktune.cli import main; sys.exit(main())",
                           *argv], cwd=cwd, capture_output=True, text=True, timeout=60)


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file and folder under `folder` with its size and mtime (ns)."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = Path(root, name)
            st = p.lstat()
            out[str(p.relative_to(folder))] = (st.st_size, st.st_mtime_ns)
    return out


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    """The working folder: a malformed YAML file, a regular file, a journal with the study quickstart
    (three trials of the fake rollout, `walktune.testing.cli`) and a read-only folder ({ro}): a read-only
    tmpfs as root (root writes through file modes), a folder closed by its mode otherwise; yields (the
    folder, why there is no read-only folder: "" when there is one)."""
    work = tmp_path_factory.mktemp("badinput")
    (work / "bad.yaml").write_text("a: [1, 2\nb: : :\n")
    (work / "plain.txt").write_text("a regular file, not a folder\n")
    made = subprocess.run([sys.executable, "-m", "walktune.testing.cli", "tune", "quickstart", "--n-trials", "3",
                           "--storage", "s.log", "--no-progress"], cwd=work, capture_output=True, text=True,
                          timeout=120)
    assert made.returncode == 0, made.stderr
    ro = work / "ro"
    ro.mkdir()
    mounted, why = False, ""
    if os.geteuid() == 0:
        proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(ro)], capture_output=True,
                              text=True)
        mounted = proc.returncode == 0
        why = "" if mounted else f"as root, a read-only folder needs a read-only tmpfs: {proc.stderr.strip()}"
    else:
        ro.chmod(0o555)
    if not why:
        assert subprocess.run(["touch", str(ro / "probe")], capture_output=True).returncode != 0  # really read-only
    try:
        yield work, why
    finally:
        if mounted:
            subprocess.run(["umount", str(ro)], check=True)
        else:
            ro.chmod(0o755)


def _fill(text: str, work: Path) -> str:
    return (text.replace("{ro}", "ro").replace("{file}", "plain.txt").replace("{bad}", "bad.yaml")
            .replace("{missing}", "no_such.yaml").replace("{log}", "s.log"))


def test_every_subcommand_of_the_help_has_cases():
    """The subcommands `walktune --help` lists (read from its output) are the ones CASES covers."""
    done = _run(["--help"], Path.cwd())
    assert done.returncode == 0, done.stderr
    listed = set(re.findall(r"^    ([a-z]+)  ", done.stdout, flags=re.MULTILINE))
    assert len(listed) >= 20 and {"simulate", "tune", "cache"} <= listed, done.stdout
    assert {argv[0] for argv, _ in CASES} == listed


def _tiered(cases: list[tuple[list[str], list[str]]]) -> list:
    """The first case of each subcommand in the fast tier, the others marked slow (about 1 s of start-up
    each: all of them take about 30 s of CPU, too much for the fast tier beside the rest)."""
    seen: set[str] = set()
    out = []
    for argv, names in cases:
        marks = [pytest.mark.slow] if argv[0] in seen else []
        seen.add(argv[0])
        out.append(pytest.param(argv, names, marks=marks, id=" ".join(argv)))
    return out


@pytest.mark.parametrize("argv, names", _tiered(CASES))
def test_bad_input_is_one_line_exit_2_and_leaves_nothing(world, argv, names):
    world, why = world
    if why and any("{ro}" in a for a in argv):
        pytest.skip(why)  # only the read-only cases: the others run
    argv = [_fill(a, world) for a in argv]
    before = _snapshot(world)
    done = _run(argv, world)
    err = done.stderr
    assert done.returncode == 2, (done.returncode, err, done.stdout[-500:])
    assert "Traceback" not in err and err.endswith("\n") and err.count("\n") == 1, err
    assert done.stdout == "", done.stdout
    for name in names:
        assert _fill(name, world) in err, (name, err)
    assert _snapshot(world) == before, err


@pytest.mark.parametrize("argv", [["studies", "--storage", "s.log"], ["cache", "info"]])
def test_a_reader_that_left_is_exit_141_without_a_traceback(world, argv):
    """`walktune studies | head`: stdout is a pipe whose reader has gone (closed here before the first
    line). BrokenPipeError is an OSError, and the OSError branch re-raised it as a traceback (exit 1)
    before the broken-pipe branch ever saw it: now exit 141 (128 + SIGPIPE), nothing on stderr."""
    work, _ = world
    r, w = os.pipe()
    os.close(r)
    try:
        done = subprocess.run([sys.executable, "-c", "import sys; from walktune.cli import main; sys.exit(main())",
                               *argv], cwd=work, stdout=w, stderr=subprocess.PIPE, text=True, timeout=60)
    finally:
        os.close(w)
    assert (done.returncode, done.stderr) == (141, "")
