"""Atomic file writes: a reader sees the old file or the whole new one, never half.

The data goes to a temporary file in the target's folder, which then replaces
the target with `os.replace` (atomic on POSIX and Windows). If the writer
raises, the temporary file is removed and the target is left as it was.
"""
from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from walktune.errors import ConfigError

__all__ = ["atomic_write", "check_writable", "write_text_atomic"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w") -> Iterator[IO]:
    """Open a temporary file to write `path` atomically; replace on success.

    mode: "w" (text, UTF-8) or "wb" (binary). Missing parent folders are
    created. A folder that cannot be created or written raises ConfigError
    "PATH: cannot write: ...".
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"atomic_write: mode must be 'w' or 'wb', got {mode!r}")
    target = Path(path)
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise ConfigError(f"{os.fspath(path)}: cannot write: {exc.strerror or exc}") from None
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, target)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write `text` (UTF-8) to `path` atomically; returns the path."""
    with atomic_write(path, "w") as handle:
        handle.write(text)
    return Path(path)


def check_writable(path: str | os.PathLike, *, option: str, folder: bool = False) -> Path:
    """`path` (a file, or a folder with `folder`) can be written later: the
    nearest existing folder on its way up is a writable directory. Nothing is
    created. Raises a one-line ConfigError naming `option` and the path."""
    out = Path(path)
    probe = out if folder else out.parent
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {os.fspath(path)}: cannot write there ({probe} is not a writable directory)")
    return out
