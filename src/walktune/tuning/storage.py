"""Where studies live: Optuna storages from a URL or a journal file path.

The default is ONE journal file for every study, ``results/studies.log``
(Optuna's `JournalStorage` with `JournalFileBackend`), relative to the
current directory. Why a journal file rather than SQLite: it is the
backend Optuna recommends for several processes writing one study on one
machine (each change is one appended line under a file lock, so two
workers lose or duplicate nothing and SQLite's "database is locked" never
happens); it needs no SQLAlchemy schema; and `optuna-dashboard
results/studies.log` opens it. Why one file for all studies: every sampler
of every study is then seen and compared in one storage (`walktune
studies`).

Other storages: ``--storage sqlite:///results/x.db`` (or any database URL
Optuna's RDBStorage takes), or a path ending in ``.log`` for another
journal file.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from walktune.errors import ConfigError

__all__ = ["DEFAULT_STORAGE", "open_storage", "storage_label"]

#: The default storage: a journal file under results/.
DEFAULT_STORAGE = os.path.join("results", "studies.log")


def storage_label(url: str | None) -> str:
    """The storage URL or path as shown to the user (default filled in)."""
    return DEFAULT_STORAGE if url is None else url


def _sqlite_path(url: str) -> Path | None:
    if url.startswith("sqlite:///"):
        rest = url[len("sqlite:///"):]
        return Path(rest) if rest and rest != ":memory:" else None
    return None


def open_storage(url: str | None = None, *, create: bool = True, source: str = "--storage") -> Any:
    """An Optuna storage for `url` (None: DEFAULT_STORAGE).

    url: 'sqlite:///FILE.db' or another database URL, or a path ending in
    '.log' (a journal file). create: make the file (and its folder) if
    missing; with create=False a missing file raises ConfigError (reading
    commands never create empty storages). source: names the option or
    field in errors.
    """
    url = storage_label(url)
    if url.endswith(".log") and "://" not in url:
        path = Path(url)
        if not path.exists():
            if not create:
                raise ConfigError(f"{source} = {url!r}: no such storage (run `walktune tune STUDY.yaml` first)")
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise ConfigError(f"{source} = {url!r}: cannot create its folder: {exc.strerror or exc}") from None
        elif path.is_dir():
            raise ConfigError(f"{source} = {url!r}: is a directory, expected a journal file ending in .log")
        from optuna.storages import JournalStorage
        from optuna.storages.journal import JournalFileBackend

        return JournalStorage(JournalFileBackend(os.fspath(path)))
    if "://" in url:
        sqlite = _sqlite_path(url)
        if sqlite is not None:
            if not sqlite.exists() and not create:
                raise ConfigError(f"{source} = {url!r}: no such storage (run `walktune tune STUDY.yaml` first)")
            sqlite.parent.mkdir(parents=True, exist_ok=True)
        import optuna

        try:
            return optuna.storages.RDBStorage(url)
        except Exception as exc:  # bad URL, missing driver, unreachable server
            raise ConfigError(f"{source} = {url!r}: cannot open: {' '.join(str(exc).split())[:200]}") from None
    raise ConfigError(
        f"{source} = {url!r}: expected a path ending in .log (journal file) or a database URL such as"
        " sqlite:///results/studies.db"
    )
