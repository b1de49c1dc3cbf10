"""Atomic file writes: a reader sees the old file or the whole new one, never half.

The data goes to a temporary file in the target's folder, which then replaces
the target with `os.replace` (atomic on POSIX and Windows). If the writer
raises, the temporary file is removed and the target is left as it was.
A write that finds no room (a full disk, a quota, a read-only filesystem:
`is_no_room`) raises WriteError, one line naming the target and saying that
nothing was half-written.
"""
from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, TypeGuard

from walktune.errors import ConfigError, WriteError

__all__ = ["NO_ROOM", "atomic_write", "check_output_dir", "check_writable", "current_umask", "is_no_room", "no_room", "no_room_hint", "write_error", "write_text_atomic"]

#: The errors of a write that found no room or no permission on its filesystem (full, over quota, read-only).
NO_ROOM = (errno.ENOSPC, errno.EDQUOT, errno.EROFS)


def is_no_room(exc: BaseException) -> TypeGuard[OSError]:
    """True for an OSError of NO_ROOM (a full disk, a quota, a read-only filesystem)."""
    return isinstance(exc, OSError) and not isinstance(exc, WriteError) and exc.errno in NO_ROOM


def no_room_hint(exc: OSError) -> str:
    """What to do after a write that found no room: free space, or write elsewhere (a read-only filesystem)."""
    if exc.errno == errno.EROFS:
        return "write to a folder on a writable filesystem"
    return "free some space (or write to another folder) and run the command again"


def write_error(path: str | os.PathLike, exc: OSError) -> WriteError:
    """The one-line WriteError of a write of `path` that found no room."""
    return WriteError(f"{os.fspath(path)}: cannot write: {exc.strerror or exc}; nothing was half-written (the file"
                      f" as it was, if any, is unchanged) and the data stored before is intact: {no_room_hint(exc)}")


@contextmanager
def no_room(path: str | os.PathLike) -> Iterator[None]:
    """Turn a write of `path` that finds no room (`is_no_room`) into `write_error`."""
    try:
        yield
    except OSError as exc:
        if not is_no_room(exc):
            raise
        raise write_error(path, exc) from None


def current_umask() -> int:
    """The process's umask, left as it was (POSIX has no call that only reads it): the permission bits a new
    file or folder does not get, which a temporary file given the target's place must drop as well."""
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
        if is_no_room(exc):
            raise write_error(path, exc) from None
        raise ConfigError(f"{os.fspath(path)}: cannot write: {exc.strerror or exc}") from None
    try:
        os.chmod(tmp, 0o666 & ~current_umask())
        handle = os.fdopen(fd, mode, encoding=None if "b" in mode else "utf-8")
        try:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        finally:
            _close(handle)
        os.replace(tmp, target)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        if is_no_room(exc):
            raise write_error(path, exc) from None
        raise


def _close(handle: IO) -> None:
    """Close `handle`; a buffer that cannot be flushed any more (a full disk) is dropped, never raised twice."""
    try:
        handle.close()
    except OSError:
        try:
            os.close(handle.fileno())
        except (OSError, ValueError):
            pass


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


def check_output_dir(path: str | os.PathLike, *, option: str = "--out") -> Path:
    """An output folder that is, or can be made, writable (nothing is created
    yet); a one-line ConfigError naming `option` otherwise."""
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{option} {os.fspath(path)}: exists and is not a directory")
    return check_writable(path, option=option, folder=True)
