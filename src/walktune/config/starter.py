"""A starter folder (`walktune init DIR`): the packaged configs and studies, laid out as in the repository.

DIR/configs/ gets the biped, the initial states and every packaged gain set
(configs/gains/*.yaml, the speed library in configs/gains/speeds/), the robot
profiles (configs/robots/), and
DIR/studies/ the packaged study files, so that the README's commands
(`walktune tune studies/quickstart.yaml ... --compare-with
configs/gains/table2.yaml`) run from DIR as from a checkout. The files are
copied byte for byte from walktune/data (`walktune.config.paths.REPO_COPIES`
maps each packaged folder to its place).

The folder is written whole or not at all: the files go to a temporary
folder beside DIR, which is then renamed to DIR (a missing or empty DIR).
"""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from walktune.config.atomic import current_umask
from walktune.config.paths import REPO_COPIES, data_file
from walktune.errors import ConfigError

__all__ = ["QUICKSTART_COMMAND", "starter_files", "write_starter"]

#: What to run in the new folder first (the README's first command).
QUICKSTART_COMMAND = ("walktune tune studies/quickstart.yaml --export results/quickstart/best_gains.yaml"
                      " --compare-with configs/gains/table2.yaml")


def starter_files() -> dict[str, Path]:
    """{path inside the starter folder: packaged file} of every file `write_starter` writes."""
    files: dict[str, Path] = {}
    for packaged, repo in REPO_COPIES:
        source = data_file(*packaged.split("/")[1:])
        if source.is_file():
            files[repo] = source
            continue
        for path in sorted(source.rglob("*.yaml")):
            files[f"{repo}/{path.relative_to(source).as_posix()}"] = path
    return files


def write_starter(folder: str | os.PathLike) -> list[str]:
    """Write the starter files into `folder` (missing, or an empty folder);
    returns their paths inside it. A non-empty folder, a file of that name or
    a folder that cannot be written is a one-line ConfigError, and nothing is
    written."""
    target = Path(folder)
    shown = os.fspath(folder)
    if target.exists() and not target.is_dir():
        raise ConfigError(f"{shown}: exists and is not a folder")
    if target.is_dir() and any(target.iterdir()):
        raise ConfigError(f"{shown}: the folder is not empty; give a new or empty folder")
    parent = target.resolve().parent
    files = starter_files()
    try:
        parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{target.name}.", suffix=".tmp"))
    except OSError as exc:
        raise ConfigError(f"{shown}: cannot write: {exc.strerror or exc}") from None
    try:
        for name, source in files.items():
            (tmp / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, tmp / name)
        os.chmod(tmp, 0o777 & ~current_umask())
        os.replace(tmp, target)  # onto a missing or empty folder (POSIX rename)
    except OSError as exc:
        shutil.rmtree(tmp, ignore_errors=True)
        raise ConfigError(f"{shown}: cannot write: {exc.strerror or exc}") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return list(files)
