"""Where the repository's configs/ folder is."""
from __future__ import annotations

from pathlib import Path

__all__ = ["repo_configs_dir"]


def repo_configs_dir() -> Path:
    """The repository's `configs/` folder.

    walktune is installed editable from its checkout, so the folder is found
    among the parents of this file (the one holding pyproject.toml and
    configs/); otherwise `./configs` of the working directory is returned
    (it may not exist: loading from it then reports the missing file).
    """
    for parent in Path(__file__).resolve().parents:
        candidate = parent / "configs"
        if (parent / "pyproject.toml").is_file() and candidate.is_dir():
            return candidate
    return Path.cwd() / "configs"
