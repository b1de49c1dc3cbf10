"""Where walktune's files are: the packaged defaults and the repository's configs/ and studies/.

The defaults ship inside the package, in `walktune/data/`, and are read
through `importlib.resources`, so that an installed wheel has them
(`data_file`): the Table I biped, the paper's initial states, the gain sets
(Tables II-III, the tuned and optimised sets in `gains/`, the speed library's
entries in `gains/speeds/`, the gaits tuned for a robot profile in
`gains/speeds_robot/`) and the study files (`studies/`). The
repository's `configs/` and `studies/` folders hold the same files for users
to read and copy (the README's commands name configs/gains/table2.yaml and
studies/quickstart.yaml). They are byte-identical copies, never edited
apart: tests/test_packaging.py fails on any difference and prints the `cp`
that syncs them (`REPO_COPIES` says which folder mirrors which).

Packaged files are usable by name wherever a file is taken: a gain set by
its file stem (``table2``, ``tuned_efficient``, ``v0.81``; a gait of
`gains/speeds_robot/` by its stem after ``robot_``: ``robot_v0.81``;
`resolve_gains_path`)
and a study by its file stem (``quickstart``; `resolve_study_path`). An
unknown name is one ConfigError line listing the known ones.
"""
from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from walktune.config.fields import did_you_mean
from walktune.errors import ConfigError

__all__ = [
    "DEFAULT_GAINS",
    "REPO_COPIES",
    "data_file",
    "gains_path",
    "is_bare_name",
    "packaged_gain_names",
    "packaged_study_names",
    "resolve_gains_path",
    "resolve_study_path",
    "repo_configs_dir",
]

#: The gain set used when none is given: the speed library's 0.81 m/s entry,
#: which walks in the default `joints` mode from fig4, fig5 and fig6 (Table II
#: falls there at 4.59 s; it walks in `ideal`).
DEFAULT_GAINS = "v0.81"

#: The packaged folders and the repository folders that mirror them
#: (package-relative, repository-relative); the repository's copies are the
#: ones the README names, the package's the ones the code reads.
REPO_COPIES = (("data/biped.yaml", "configs/biped.yaml"),
               ("data/initial_states.yaml", "configs/initial_states.yaml"),
               ("data/gains", "configs/gains"),
               ("data/studies", "studies"),
               ("data/robots", "configs/robots"))


def data_file(*parts: str) -> Path:
    """A file of the packaged defaults, e.g. data_file("gains", "table2.yaml").

    walktune is installed as plain files (not zipped), so the resource is a
    path on disk; error messages name it.
    """
    return Path(str(resources.files("walktune").joinpath("data", *parts)))  # a plain path on disk (not zipped)


#: The folder of the gaits tuned for a robot profile (data/gains/ROBOT_GAINS) and the prefix of their names.
ROBOT_GAINS, ROBOT_PREFIX = "speeds_robot", "robot_"


def _packaged_gain_files() -> dict[str, Path]:
    """name -> file of every packaged gain set: data/gains/*.yaml, the speed library's data/gains/speeds/*.yaml
    and, named ROBOT_PREFIX + stem, the robot gaits of data/gains/speeds_robot/*.yaml (the same stems)."""
    files = sorted(data_file("gains").glob("*.yaml")) + sorted(data_file("gains", "speeds").glob("*.yaml"))
    robot = sorted(data_file("gains", ROBOT_GAINS).glob("*.yaml"))
    return {p.stem: p for p in files} | {ROBOT_PREFIX + p.stem: p for p in robot}


def packaged_gain_names() -> list[str]:
    """The names of the packaged gain sets (file stems of data/gains and data/gains/speeds, robot_STEM of
    data/gains/speeds_robot), sorted."""
    return sorted(_packaged_gain_files())


def packaged_study_names() -> list[str]:
    """The names of the packaged study files (file stems of data/studies), sorted."""
    return sorted(p.stem for p in data_file("studies").glob("*.yaml"))


def gains_path(name: str = DEFAULT_GAINS) -> Path:
    """The packaged gain file of a named set ('table2', 'table3', 'v0.81', ...)."""
    found = _packaged_gain_files().get(name)
    return found if found is not None else data_file("gains", f"{name}.yaml")


def is_bare_name(text: str) -> bool:
    """A name, not a path: no folder and no .yaml/.yml ending (``table2``, ``v0.81``)."""
    return os.sep not in text and "/" not in text and not text.endswith((".yaml", ".yml"))


def resolve_gains_path(spec: str | os.PathLike | None, *, option: str = "--gains",
                       folder: str | os.PathLike | None = None) -> Path:
    """The gain file that a command-line argument or a file's field names.

    None: the packaged default (DEFAULT_GAINS). A file (relative paths read
    from `folder` when given, e.g. a study file's folder, else the working
    directory): that file. A bare name (`is_bare_name`) that is not a file
    there: the packaged set of that name; an unknown one is a ConfigError
    "OPTION 'NAME': no such file, and not a packaged gain set (NAMES); did you mean N?".
    Any other path is returned as given (the loader says it is missing).
    """
    if spec is None:
        return gains_path(DEFAULT_GAINS)
    text = os.fspath(spec)
    path = Path(text)
    if folder is not None and not path.is_absolute():
        path = Path(os.path.normpath(Path(folder) / path))
    if not is_bare_name(text) or path.is_file():
        return path
    known = _packaged_gain_files()
    if text not in known:
        raise ConfigError(f"{option} {text!r}: no such file, and not a packaged gain set ({', '.join(sorted(known))})"
                          + did_you_mean(text, known))
    return known[text]


def resolve_study_path(spec: str | os.PathLike, *, option: str = "STUDY") -> Path:
    """The study file a command-line argument names: a file, or a packaged
    study by name (``quickstart``; `is_bare_name` and not a file here). An
    unknown name is a ConfigError listing the packaged ones."""
    text = os.fspath(spec)
    if not is_bare_name(text) or Path(text).is_file():
        return Path(text)
    known = packaged_study_names()
    if text not in known:
        raise ConfigError(f"{option} {text!r}: no such file, and not a packaged study ({', '.join(known)})"
                          + did_you_mean(text, known))
    return data_file("studies", f"{text}.yaml")


def repo_configs_dir() -> Path:
    """The repository's `configs/` folder (the user-facing copies of the defaults).

    Found among the parents of this file (the checkout holding pyproject.toml
    and configs/) when walktune runs from its checkout; otherwise `./configs`
    of the working directory (it may not exist). The code reads its defaults
    from `data_file`, never from here.
    """
    for parent in Path(__file__).resolve().parents:
        candidate = parent / "configs"
        if (parent / "pyproject.toml").is_file() and candidate.is_dir():
            return candidate
    return Path.cwd() / "configs"
