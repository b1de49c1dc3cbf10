"""The README and the documentation pages hold on a fresh clone.

Their commands are extracted (each line of their ```bash blocks, split at
`&&`, and each inline `walktune ...` code span that is not a synopsis with
placeholders) and run in order, the README's first, then the pages' in the
order of the site's nav (mkdocs.yml; a command already run is not run
again), in a copy of the repository's files (what a clone has: no results/,
no studies), with shorter durations. A block shown and not to be run is
fenced as ```text (or any language but bash).
Not run: `pip install ...` (this environment is installed already) and
`python -m pytest -q` (this run). The Python API block runs as a script there.
"""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"

_MODE = "MODE"  # the README writes `--actuation MODE` for "either mode": both are run
_NOT_RUN = ("pip install", "python -m pytest")


def doc_pages() -> list[Path]:
    """The documentation pages written in docs/, in the order of the site's nav
    (the generated pages, cli.md and api.md, are not files)."""
    import yaml

    nav = yaml.safe_load((REPO / "mkdocs.yml").read_text())["nav"]
    pages = [REPO / "docs" / page for entry in nav for page in entry.values()]
    return [p for p in pages if p.is_file()]


def _spans(text: str) -> list[tuple[int, str]]:
    """(offset, text) of the README's commands: lines of ```bash blocks and inline code spans."""
    found: list[tuple[int, str]] = []
    blocks = list(re.finditer(r"```(\w*)\n(.*?)```", text, re.S))
    for b in blocks:
        if b.group(1) == "bash":
            for k, line in enumerate(b.group(2).splitlines()):
                if line.strip():
                    found.append((b.start() + k, line.strip()))
    outside = re.sub(r"```.*?```", lambda m: " " * len(m.group(0)), text, flags=re.S)
    for m in re.finditer(r"`([^`]+)`", outside):
        code = " ".join(m.group(1).split())
        if code.startswith("walktune "):
            found.append((m.start(), code))
    return sorted(found)


def _is_synopsis(command: str) -> bool:
    """A usage line with placeholders (G.yaml, STUDY, [--opt], a|b, ...), not a command to run."""
    words = command.replace(_MODE, "").split()
    return any(c in command for c in "[]|") or "..." in command or any(re.search(r"[A-Z]", w) for w in words)


def readme_commands(sources: list[Path] | None = None) -> list[str]:
    """The runnable commands of `sources` (default: the README alone), in order, `MODE` expanded to ideal
    and joints; each `a && b` split; each command once."""
    out: list[str] = []
    texts = [text for source in (sources or [README]) for _, text in _spans(source.read_text())]
    for text in texts:
        for part in (p.strip() for p in text.split("&&")):
            if part.startswith(_NOT_RUN) or not part.startswith("walktune ") or _is_synopsis(part):
                continue
            for command in ([part.replace(_MODE, m) for m in ("ideal", "joints")] if _MODE in part else [part]):
                if command not in out:
                    out.append(command)
    return out


def _set(argv: list[str], option: str, value: str) -> list[str]:
    if option in argv:
        argv = list(argv)
        argv[argv.index(option) + 1] = value
        return argv
    return [*argv, option, value]


def shortened(command: str) -> list[str]:
    """The command's argv with the README's long runs cut short (the same options otherwise)."""
    argv = shlex.split(command, comments=True)[1:]
    sub = argv[0]
    if sub == "tune":
        argv = _set(argv, "--n-trials", "2")
    elif sub == "export":
        argv = _set(argv, "--trial", "1")  # the README's trial 586 of 600; a 2-trial study has trials 0 and 1
    elif sub in ("simulate", "animate"):
        pushes = [float(argv[i + 1].split(":")[0]) for i, a in enumerate(argv) if a == "--push"]
        argv = _set(argv, "--duration", f"{max(pushes, default=0.5) + 0.5:g}")
    elif sub == "compare":
        argv = _set(argv, "--duration", "6.5")  # the latest push ends at 6 s
    elif sub == "reproduce":
        argv = [*argv, "--quick", "--only", "speeds", "--modes", "joints", "--no-figures"]
    elif sub == "uncertainty":
        argv = [*argv, "--trials", "2", "--sim-duration", "1"]
    elif sub == "robustness":
        argv = _set(_set(argv, "--episodes", "2"), "--max-steps", "10")
    return argv


@pytest.fixture(scope="module")
def clone(tmp_path_factory) -> Path:
    """A copy of the files a clone has (tracked, or new and not ignored), without results/."""
    root = tmp_path_factory.mktemp("clone")
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=REPO,
                            capture_output=True, check=True).stdout.decode().split("\0")
    for name in filter(None, listed):
        if name.startswith("results/") and name != "results/.gitkeep":
            continue
        src = REPO / name
        if src.is_file():
            (root / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, root / name)
    assert not (root / "results" / "studies.log").exists()
    return root


def _run(clone: Path, argv: list[str], timeout: float = 900) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(clone / "src")}
    code = "import sys; from walktune.cli import main; sys.exit(main())"
    return subprocess.run([sys.executable, "-c", code, *argv], cwd=clone, env=env, capture_output=True,
                          text=True, timeout=timeout)


def test_the_two_setup_commands_come_first():
    first, second = [text for _, text in _spans(README.read_text())][:2]
    assert first.startswith("pip install -e . && walktune tune studies/quickstart.yaml")
    assert second.startswith("pip install -e '.[") and second.endswith("python -m pytest -q")


def test_the_commands_found_are_the_ones_expected():
    """The extraction sees the README's tour and the pages' commands (a guard against a parser that finds
    nothing)."""
    readme = readme_commands()
    assert readme[0].startswith("walktune tune studies/quickstart.yaml")
    tour = {"simulate", "tune", "compare", "export", "stability", "library", "animate", "report", "init"}
    assert tour <= {shlex.split(c)[1] for c in readme}
    commands = readme_commands([README, *doc_pages()])
    subs = [shlex.split(c)[1] for c in commands]
    assert {"tune", "export", "simulate", "animate", "compare", "reproduce", "uncertainty", "studies"} <= set(subs)
    tune_cmaes = next(i for i, c in enumerate(commands) if "efficient_walking_cmaes.yaml" in c)
    export = next(i for i, c in enumerate(commands) if c.startswith("walktune export efficient_walking_cmaes"))
    assert tune_cmaes < export  # the study is made before it is exported from


def test_the_pages_add_commands_of_their_own():
    """The pages' extraction sees their commands (the report, the study commands of the tuning page)."""
    shown = readme_commands([README, *doc_pages()])
    assert shown[:len(readme_commands())] == readme_commands()
    assert "walktune report quickstart --out results/quickstart/report" in shown
    assert "walktune best quickstart" in shown[len(readme_commands()):]


@pytest.mark.slow
def test_every_command_shown_runs_on_a_fresh_clone_in_order(clone):
    failures = []
    for command in readme_commands([README, *doc_pages()]):
        argv = shortened(command)
        proc = _run(clone, argv)
        if proc.returncode != 0:
            failures.append(f"{command!r} (run as {' '.join(argv)!r}): exit {proc.returncode}: "
                            f"{(proc.stderr or proc.stdout).strip()[-400:]}")
    assert not failures, "\n".join(failures)
    assert (clone / "results" / "quickstart" / "best_gains.yaml").is_file()
    assert (clone / "results" / "tuned_efficient.yaml").is_file()
    assert (clone / "results" / "table2_ideal.gif").is_file()


def test_the_python_api_block_runs_on_a_fresh_clone(clone):
    """The first Python block of the README and the pages (the tour's Python API)."""
    text = "\n".join(source.read_text() for source in [README, *doc_pages()])
    code = re.search(r"```python\n(.*?)```", text, re.S).group(1)
    env = {**os.environ, "PYTHONPATH": str(clone / "src")}
    proc = subprocess.run([sys.executable, "-c", code], cwd=clone, env=env, capture_output=True, text=True,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    status, speed, cot = proc.stdout.split()
    assert status == "walking" and 0.7 < float(speed) < 0.9 and 0.0 < float(cot) < 0.5


def test_no_path_outside_the_repository_is_cited():
    text = README.read_text()
    assert not re.search(r"(?<![\w.])(shared/|/work/|\.\./)", text)
    for target in re.findall(r"\]\(([^)#]+)\)", text):  # every link and image exists in the repository
        if "://" not in target:
            assert (REPO / target).exists(), target
    spans = [code for source in [README, *doc_pages()] for _, code in _spans(source.read_text())]
    for page in doc_pages():  # the pages' own links: mkdocs build --strict (tests/test_docs.py)
        assert not re.search(r"(?<![\w.])(shared/|/work/)", page.read_text()), page
    for code in spans:
        for word in shlex.split(code.replace("\\|", " ")):
            if re.match(r"^(configs|studies|docs|tests)/[\w./-]+\.\w+$", word):
                assert (REPO / word).exists(), (code, word)


def test_the_quickstart_takes_as_long_in_the_readme_as_in_its_study_file():
    readme = README.read_text()
    study = (REPO / "studies" / "quickstart.yaml").read_text()
    comments = " ".join(line.lstrip("#").strip() for line in study.splitlines() if line.startswith("#"))
    claim = re.search(r"48 trials, (about [\w ]+?) on two cores", " ".join(readme.split())).group(1)
    assert f"{claim} on two cores" in comments, claim
    assert re.search(r"^n_trials: 48$", study, re.M)


def test_the_readme_gifs_are_small():
    for gif in re.findall(r"\((docs/animations/[\w.-]+\.gif)\)", README.read_text()):
        assert (REPO / gif).stat().st_size <= 1_000_000, gif


def test_no_page_uses_a_double_backtick_span():
    """The extraction reads single-backtick spans; a ``double`` one shifts the pairing of every later span
    (a page's commands would silently go unrun)."""
    for page in [README, *doc_pages()]:
        outside = re.sub(r"```.*?```", "", page.read_text(), flags=re.S)
        assert "``" not in outside, f"{page}: a double-backtick code span; use single backticks"
