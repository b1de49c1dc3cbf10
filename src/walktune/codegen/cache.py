"""The kernel cache: a private folder of compiled libraries, each sealed.

walktune loads compiled C from this folder (`ca.external`, `ctypes.CDLL`),
so whoever can write to it can run code as the user: it is treated as a
security boundary, as a well-kept tool treats its cache.

- Where: $WALKTUNE_CACHE, else $XDG_CACHE_HOME/walktune (~/.cache/walktune).
- Private: made 0700; a folder that is not owned by the user, or that group
  or others may write, is refused (`UnsafeCacheError`, one line: what to do).
- Sealed: a library is written under a temporary name, then its size and
  SHA-256 go to a sidecar (`NAME.so.json`), then it is renamed into place
  (`seal`). Before a library is loaded, `valid` checks it against its
  sidecar; a library without one, truncated, zero-byte or changed is not
  loaded: it is removed and built again (`discard`). The hash is computed
  once: a library that matched it is recorded in its sidecar with its
  identity (device, inode, size, mtime and ctime, in ns), and a later load
  that finds the same identity skips the hash. Any write to the file, a
  restored mtime included, changes its ctime, and a replaced file has
  another inode, so a changed library is hashed again and refused. Only a
  library whose last change is at least RACY_S older than the hash is
  recorded (file times tick coarsely: a change in the same tick would keep
  them, as git's "racily clean" index entries).
  `build_once` does it all for one library (the optimiser's flows).
- Plain data: job files are JSON (`write_json`), never pickle.
- Bounded: after each build, libraries beyond `max_bytes()` are removed
  (`evict`; a load marks a library used): first those unused for
  STALE_DAYS (least recently used first), then the mode-specialised ones
  (the generic kernels serve while the background compiler builds one
  again), then the others (a run waits on their compile).

`python -m walktune.codegen.cache seal TMP LIB` seals a library built by the
detached background compiler (a shell command).
"""
from __future__ import annotations

import fcntl
import hashlib
import json
import os
import shutil
import stat
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from walktune.errors import ConfigError, WalktuneError

__all__ = ["DEFAULT_MAX_MB", "PROCESSOR_FILE", "STALE_DAYS", "UnsafeCacheError", "build_once", "cache_dir", "clear",
           "compilers", "discard", "entries", "evict", "eviction_order", "info", "max_bytes", "private_dir", "seal",
           "touch", "valid", "write_json"]

#: MB the cache may hold before libraries go (`evict`; WALKTUNE_CACHE_MAX_MB
#: overrides). A quickstart and `reproduce` filled 52 MB (the generic kernels
#: about 5 MB, a few hundred specialised modes of 0.1-0.5 MB each), the
#: optimiser's libraries are 2-4 MB each; a user who ran every profile and
#: friction setting filled 260 MB (1115 libraries, mostly mode-specialised),
#: beyond the former 256 MB: libraries were evicted and compiled again (a
#: sampled run took 237 ms instead of 142 ms until they were back). 1024 MB
#: keeps that whole set about four times over (a kernel version's new set
#: beside the old one until the old one is stale), and still stops the growth
#: of a cache that serves many bipeds, compilers or walktune versions.
DEFAULT_MAX_MB = 1024
#: days: a library unused this long goes before any other when the cache is full (an older walktune's,
#: compiler's or biped's, which no run asks for again)
STALE_DAYS = 14.0
#: the names of the mode-specialised libraries (`walktune.codegen.names.special_name`): after the stale ones,
#: these go first (a missing one is queued for the background compiler; the generic kernels serve meanwhile)
SPECIAL_PREFIX = "special_"
SIDECAR = ".json"
#: s: a library's identity is recorded in place of hashing it again only when its ctime is this much
#: older than the hash that matched (module docstring)
RACY_S = 2.0


class UnsafeCacheError(ConfigError):
    """The kernel cache folder is not private to the user (CLI exit status 2)."""


def cache_dir() -> Path:
    """Where compiled kernels live: $WALKTUNE_CACHE, else $XDG_CACHE_HOME/walktune (~/.cache/walktune)."""
    d = os.environ.get("WALKTUNE_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "walktune")
    return Path(d)


def private_dir(path: Path | None = None) -> Path:
    """The cache folder, made 0700 if missing; UnsafeCacheError when it is
    not a folder owned by this user, or group or others may write to it."""
    path = Path(path or cache_dir())
    if not path.exists():
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
        os.chmod(path, 0o700)  # the mode is exact whatever the umask
    st = os.stat(path)
    fix = "or set WALKTUNE_CACHE to a private folder of yours"
    if not stat.S_ISDIR(st.st_mode):
        raise UnsafeCacheError(f"kernel cache {path}: not a folder; remove it, {fix}")
    if st.st_uid != os.geteuid():
        raise UnsafeCacheError(f"kernel cache {path}: owned by uid {st.st_uid}, not by you (uid {os.geteuid()}): "
                               f"walktune runs the libraries it finds there; {fix}")
    if st.st_mode & 0o022:
        who = " and ".join(w for w, bit in (("group", 0o020), ("others", 0o002)) if st.st_mode & bit)
        raise UnsafeCacheError(f"kernel cache {path}: writable by {who} "
                               f"(mode {stat.S_IMODE(st.st_mode):04o}): another user could plant code that walktune "
                               f"runs; check its files, then chmod 700 {path}, {fix}")
    return path


def _sidecar(lib: Path) -> Path:
    return lib.with_name(lib.name + SIDECAR)


def _digest(path: Path) -> tuple[int, str]:
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
            size += len(block)
    return size, h.hexdigest()


def write_json(path: Path, data: object) -> None:
    """Write `data` as JSON to `path` atomically (a temporary file in the same folder, mode 0600, then a rename)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(data, fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def seal(tmp: Path, lib: Path) -> None:
    """Move a freshly built library `tmp` to `lib`: its size and SHA-256 are
    recorded in the sidecar first, then `lib` appears atomically (a reader
    never sees a library without its sidecar), then the cache is bounded."""
    size, sha = _digest(tmp)
    if size == 0:
        raise OSError(f"{tmp}: the compiler wrote an empty library")
    write_json(_sidecar(lib), {"size": size, "sha256": sha, "built": time.time()})
    os.replace(tmp, lib)
    evict(keep=lib)


def _identity(st: os.stat_result) -> list[int]:
    """What any change to a file changes: device, inode, size, mtime and ctime (ns)."""
    return [st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns]


def valid(lib: Path) -> bool:
    """True if `lib` is there and matches the size and SHA-256 of its
    sidecar (hashed once while its identity stays the same: module
    docstring); a library that is there but does not match is discarded
    (then missing: the caller builds it again)."""
    try:
        st = os.stat(lib)
    except OSError:
        return False
    try:
        with open(_sidecar(lib)) as fh:
            seal_ = json.load(fh)
        ok = isinstance(seal_, dict) and seal_.get("size") == st.st_size > 0
        if ok and seal_.get("verified") != _identity(st):
            ok = _digest(lib) == (seal_["size"], seal_.get("sha256"))
            if ok and st.st_ctime_ns < time.time_ns() - RACY_S * 1e9:
                try:
                    write_json(_sidecar(lib), {**seal_, "verified": _identity(st)})
                except OSError:  # not recorded (a full disk): hashed again next time
                    pass
    except (OSError, ValueError):
        ok = False
    if ok:
        touch(lib)
    else:
        print(f"walktune: kernel library {lib} is damaged or unsealed (size {st.st_size} B): removed, it is "
              "built again", file=sys.stderr, flush=True)
        discard(lib)
    return ok


def discard(lib: Path) -> None:
    """Remove a library and its sidecar."""
    for p in (lib, _sidecar(lib)):
        p.unlink(missing_ok=True)


def touch(lib: Path) -> None:
    """Mark a library used now (its sidecar's mtime: `evict` removes the least recently used first)."""
    try:
        os.utime(_sidecar(lib))
    except OSError:
        pass


def build_once(lib: Path, build: Callable[[Path], Path]) -> Path:
    """`lib`, checked (`valid`), else built once: `build(tmp)` writes the
    library into a temporary folder `tmp` of the cache and returns its path,
    which is then sealed into `lib`; concurrent processes wait on a file
    lock (LIB.lock) and the later ones load the first one's. The cache folder
    is checked first (`private_dir`). Returns `lib`."""
    private_dir(lib.parent)
    if valid(lib):
        return lib
    with open(lib.with_suffix(".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not valid(lib):
            tmp = Path(tempfile.mkdtemp(dir=lib.parent, prefix="build-"))
            try:
                seal(Path(build(tmp)), lib)
            finally:
                shutil.rmtree(tmp, ignore_errors=True)
    return lib


def max_bytes() -> int:
    """The cache's size bound, B: WALKTUNE_CACHE_MAX_MB (MB), else DEFAULT_MAX_MB."""
    raw = os.environ.get("WALKTUNE_CACHE_MAX_MB", "")
    try:
        mb = float(raw) if raw else DEFAULT_MAX_MB
    except ValueError:
        raise ConfigError(f"WALKTUNE_CACHE_MAX_MB={raw!r}: expected a number of MB (default {DEFAULT_MAX_MB})")
    if not mb > 0:
        raise ConfigError(f"WALKTUNE_CACHE_MAX_MB={raw!r}: expected a number of MB > 0 (default {DEFAULT_MAX_MB})")
    return int(mb * 1e6)


def entries(path: Path | None = None) -> list[tuple[Path, int, float]]:
    """The libraries of the cache: (path, bytes, last used), least recently used first."""
    out = []
    for lib in Path(path or cache_dir()).glob("*.so"):
        try:
            size = lib.stat().st_size
            used = _sidecar(lib).stat().st_mtime if _sidecar(lib).exists() else lib.stat().st_mtime
        except OSError:
            continue
        out.append((lib, size, used))
    return sorted(out, key=lambda e: (e[2], e[0].name))


def eviction_order(libs: list[tuple[Path, int, float]], now: float | None = None) -> list[tuple[Path, int, float]]:
    """`entries` in the order `evict` removes them: those unused for STALE_DAYS, then the mode-specialised
    ones (SPECIAL_PREFIX), then the others; least recently used first within each."""
    now = time.time() if now is None else now

    def tier(entry: tuple[Path, int, float]) -> int:
        lib, _, used = entry
        if now - used > STALE_DAYS * 86400:
            return 0
        return 1 if lib.name.startswith(SPECIAL_PREFIX) else 2
    return sorted(libs, key=lambda e: (tier(e), e[2], e[0].name))


def evict(*, keep: Path | None = None, cap: int | None = None, path: Path | None = None) -> list[Path]:
    """Remove libraries (and their lock and marker files) in `eviction_order`
    until the cache holds at most `cap` B (default `max_bytes()`); `keep` is
    never removed. Returns the removed libraries. A process that has a
    removed library loaded keeps using it (the file lives on until
    unmapped); the next one builds it again."""
    cap = max_bytes() if cap is None else cap
    libs = entries(path or (keep.parent if keep else None))
    total = sum(size for _, size, _ in libs)
    removed = []
    for lib, size, _ in eviction_order(libs):
        if total <= cap:
            break
        if keep is not None and lib == keep:
            continue
        discard(lib)
        for suffix in (".lock", ".so.queued", ".so.building"):
            Path(str(lib)[:-3] + suffix).unlink(missing_ok=True)
        total -= size
        removed.append(lib)
    return removed


#: the background compilers' stderr, in the cache
BACKGROUND_LOG = "background.log"
#: the files walktune makes in the cache (`clear` removes these, nothing else)
#: the remembered `platform.processor()` of this host (`walktune.codegen.toolchain.processor`)
PROCESSOR_FILE = "processor.json"
_OURS = ("*.so", "*.so.json", "*.lock", "*.so.queued", "*.so.building", "special-*.job", "special-*.job.*.tmp",
         "background.log", PROCESSOR_FILE)
#: the lock the one background compiler of mode-specialized kernels holds (its pid inside)
SPECIAL_LOCK = "special.lock"


def compilers(path: Path | None = None) -> list[int]:
    """The pids of the background compilers working in the cache now."""
    path = Path(path or cache_dir())
    pids = []
    for marker in path.glob("*.so.building"):
        try:
            pid = int(marker.read_text())
            os.kill(pid, 0)
        except (OSError, ValueError):
            continue
        pids.append(pid)
    lock = path / SPECIAL_LOCK
    if lock.exists():
        with open(lock, "a+") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:  # held: the compiler of specialized kernels runs
                fh.seek(0)
                text = fh.read().strip()
                pids.append(int(text) if text.isdigit() else -1)
    return sorted(set(pids))


def info(path: Path | None = None) -> dict[str, Any]:
    """Plain data about the cache: path, exists, private (None, or why not),
    bytes (walktune's files), libraries (count per kind: kernels, special,
    optimize), jobs (queued), max_bytes, compilers (pids of the running
    background compilers), log (the background compilers' log, if any)."""
    path = Path(path or cache_dir())
    out: dict[str, Any] = {"path": str(path), "exists": path.is_dir(), "private": None, "bytes": 0, "libraries": {},
                 "jobs": 0, "max_bytes": max_bytes(), "compilers": [], "log": None}
    if not out["exists"]:
        return out
    try:
        private_dir(path)
    except UnsafeCacheError as exc:
        out["private"] = str(exc)
    files = {p for pattern in _OURS for p in path.glob(pattern) if p.is_file()}
    out["bytes"] = sum(p.stat().st_size for p in files) + sum(
        f.stat().st_size for d in path.glob("build-*") for f in d.rglob("*") if f.is_file())
    for lib, _, _ in entries(path):
        kind = lib.name.split("_", 1)[0]
        out["libraries"][kind] = out["libraries"].get(kind, 0) + 1
    out["jobs"] = len(list(path.glob("special-*.job")))
    out["compilers"] = compilers(path)
    if (path / BACKGROUND_LOG).exists():
        out["log"] = str(path / BACKGROUND_LOG)
    return out


class BusyCacheError(WalktuneError):
    """`clear` while a background compiler works in the cache."""


def clear(path: Path | None = None) -> tuple[int, int]:
    """Remove walktune's files from the cache (libraries, sidecars, locks,
    markers, jobs, build folders, the log; nothing else): (files, bytes)
    removed. BusyCacheError while a background compiler runs."""
    path = private_dir(path)
    pids = compilers(path)
    if pids:
        shown = " ".join(str(p) for p in pids if p > 0)
        raise BusyCacheError(f"kernel cache {path}: a background compiler is running"
                             f"{f' (pid {shown})' if shown else ''}: wait until `walktune cache info` shows none"
                             f"{f', or stop it (kill {shown})' if shown else ''}, then clear again")
    n = size = 0
    for p in sorted({p for pattern in _OURS + (SPECIAL_LOCK,) for p in path.glob(pattern) if p.is_file()}):
        size += p.stat().st_size
        p.unlink(missing_ok=True)
        n += 1
    for d in path.glob("build-*"):
        if d.is_dir():
            size += sum(f.stat().st_size for f in d.rglob("*") if f.is_file())
            shutil.rmtree(d, ignore_errors=True)
            n += 1
    return n, size


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 3 or args[0] != "seal":
        print("usage: python -m walktune.codegen.cache seal TMP LIB", file=sys.stderr)
        return 2
    seal(Path(args[1]), Path(args[2]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
