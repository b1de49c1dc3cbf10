"""Where studies live: Optuna storages from a URL or a journal file path.

The default is ONE journal file for every study, ``results/studies.log``
(Optuna's `JournalStorage` with `JournalFileBackend`), relative to the
current directory, or the storage named by the environment variable
``WALKTUNE_STORAGE``. Why a journal file rather than SQLite: it is the
backend Optuna recommends for several processes writing one study on one
machine (each change is one appended line under a file lock, so two
workers lose or duplicate nothing and SQLite's "database is locked" never
happens); it needs no SQLAlchemy schema; and `optuna-dashboard
results/studies.log` opens it. A torn last line (a crash mid-write) is
repaired before the next append, and reported to readers
(`walktune.tuning.study_runtime.journal`).

Other storages:
- ``postgresql://USER[:PASS]@HOST[:PORT]/DB``: many workers on many
  machines (Optuna's RDBStorage through psycopg 3, the ``postgres`` extra).
  The connection is checked first (`CONNECT_TIMEOUT` s), so an unreachable
  server, a wrong password or a missing database is one ConfigError naming
  the URL without its password. The schema is created once, under a
  PostgreSQL advisory lock, so workers starting at the same moment on an
  empty database do not race (Optuna's table creation is not safe against
  a concurrent creator). Workers record a
  heartbeat (`HEARTBEAT_INTERVAL`, `GRACE_PERIOD`; environment variable
  ``WALKTUNE_HEARTBEAT=INTERVAL,GRACE`` in seconds): the trial of a worker
  that stopped beating is marked FAIL and, with ``retry=True``, re-queued by
  Optuna's `RetryHeartbeatStaleTrialCallback` (Optuna 5: the former RetryFailedTrialCallback).
- ``sqlite:///FILE.db`` or another database URL Optuna's RDBStorage takes.
- a path ending in ``.log``: another journal file.

`storage_lock` is the lock a worker holds while it counts the trials and
creates one (so that ``n_trials`` is a global total): a PostgreSQL advisory
lock, or an flock on ``FILE.walktune-lock`` beside a journal or SQLite file
(another database: a lock in the user's private folder,
`walktune.tuning.study_runtime.lockfile`). A writer (`open_storage` with create=True,
`storage_lock`) makes a missing folder of a journal or SQLite file, with
one line on stderr; a reader of a missing file gets a one-line error.
"""
from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any
from urllib.parse import quote, unquote, urlsplit

from walktune.config.atomic import is_no_room, write_error
from walktune.errors import ConfigError, WalktuneError
from walktune.tuning.study_runtime import journal
from walktune.tuning.study_runtime.lockfile import held, lock_path_for
from walktune.tuning.study_runtime.redaction import redact, scrub

log = logging.getLogger(__name__)

__all__ = [
    "CONNECT_TIMEOUT",
    "DEFAULT_STORAGE",
    "GRACE_PERIOD",
    "HEARTBEAT_INTERVAL",
    "STORAGE_ENV",
    "heartbeat_settings",
    "init_storage",
    "is_journal",
    "is_postgres",
    "open_storage",
    "redact",
    "storage_label",
    "storage_lock",
    "trial_counts",
    "uncached",
]

#: The default storage: a journal file under results/.
DEFAULT_STORAGE = os.path.join("results", "studies.log")
#: Environment variable naming the storage when no --storage is given.
STORAGE_ENV = "WALKTUNE_STORAGE"
#: Seconds to wait for a database server before giving up.
CONNECT_TIMEOUT = 10
#: Seconds between heartbeats of a running trial (RDB storages).
HEARTBEAT_INTERVAL = 10
#: Seconds without a heartbeat after which a RUNNING trial is stale.
GRACE_PERIOD = 40
_HEARTBEAT_ENV = "WALKTUNE_HEARTBEAT"
_SCHEMA_LOCK = 0x77616C6B  # advisory lock keys ('walk', 'tune')
_CLAIM_LOCK = 0x74756E65


def storage_label(url: str | None) -> str:
    """The storage URL or path as given (default filled in: WALKTUNE_STORAGE, else DEFAULT_STORAGE)."""
    if url is None:
        url = os.environ.get(STORAGE_ENV) or DEFAULT_STORAGE
    return url


def is_journal(url: str | None) -> bool:
    url = storage_label(url)
    return url.endswith(".log") and "://" not in url


def is_postgres(url: str | None) -> bool:
    return storage_label(url).split("://", 1)[0].split("+", 1)[0] in ("postgresql", "postgres")


def heartbeat_settings() -> tuple[int, int]:
    """(heartbeat interval s, grace period s): WALKTUNE_HEARTBEAT or the defaults."""
    text = os.environ.get(_HEARTBEAT_ENV, "")
    if not text:
        return HEARTBEAT_INTERVAL, GRACE_PERIOD
    try:
        interval, grace = (int(x) for x in text.split(","))
        if interval < 1 or grace <= interval:
            raise ValueError
    except ValueError:
        raise ConfigError(f"{_HEARTBEAT_ENV} = {text!r}: expected INTERVAL,GRACE in whole seconds,"
                          " 1 <= INTERVAL < GRACE") from None
    return interval, grace


def _postgres_url(url: str, source: str) -> tuple[str, str]:
    """(SQLAlchemy URL with the psycopg driver, libpq URL) of a postgresql:// URL; malformed: ConfigError."""
    shown = redact(url)
    try:
        parts = urlsplit(url)
        port = parts.port
    except ValueError as exc:
        raise ConfigError(f"{source} = {shown!r}: malformed URL ({scrub(str(exc), url)});"
                          " expected postgresql://USER[:PASS]@HOST[:PORT]/DB (percent-encode / ? # in the"
                          " password: %2F %3F %23)") from None
    scheme = parts.scheme
    if scheme not in ("postgresql", "postgres", "postgresql+psycopg"):
        raise ConfigError(f"{source} = {shown!r}: driver {scheme!r} not supported; use postgresql://"
                          " (psycopg 3, pip install 'walktune[postgres]')")
    db = parts.path.lstrip("/")
    problems = []
    if not parts.hostname:
        problems.append("no HOST")
    if not parts.username:
        problems.append("no USER")
    if not db or "/" in db:
        problems.append("no database name (/DB)")
    if parts.query or parts.fragment:
        problems.append("unexpected ?query or #fragment")
    if port is not None and not 0 < port < 65536:
        problems.append(f"port {port} out of range")
    if problems:
        raise ConfigError(f"{source} = {shown!r}: malformed URL ({', '.join(problems)});"
                          " expected postgresql://USER[:PASS]@HOST[:PORT]/DB")
    # USER and PASS percent-encoded again, so that an unescaped @ or : in the
    # password is read by libpq and SQLAlchemy as urlsplit read it (never as the host)
    cred = quote(unquote(parts.username or ""), safe="")
    if parts.password is not None:
        cred += ":" + quote(unquote(parts.password), safe="")
    rest = f"{cred}@{parts.netloc.rsplit('@', 1)[1]}{parts.path}"
    return f"postgresql+psycopg://{rest}", f"postgresql://{rest}"


_pg_connections: dict[str, Any] = {}


def _pg_connect(libpq_url: str, shown: str, source: str, *, url: str) -> Any:
    """A cached autocommit psycopg connection (for the advisory locks); errors as one-line ConfigError."""
    conn = _pg_connections.get(libpq_url)
    if conn is not None and not conn.closed:
        return conn
    try:
        # imported here: it loads psycopg, which only this needs (start-up speed)
        import psycopg
    except ImportError:
        raise ConfigError(f"{source} = {shown!r}: PostgreSQL needs psycopg: pip install 'walktune[postgres]'"
                          ) from None
    try:
        conn = psycopg.connect(libpq_url, connect_timeout=CONNECT_TIMEOUT, autocommit=True)
    except psycopg.Error as exc:
        text = " ".join(scrub(str(exc), url).split()) or type(exc).__name__
        raise ConfigError(f"{source} = {shown!r}: cannot connect: {text[:300]}") from None
    _pg_connections[libpq_url] = conn
    return conn


def _error_text(exc: BaseException, url: str) -> str:
    """A driver's error as one line of at most 200 characters, without any piece of `url`'s secrets."""
    return " ".join(scrub(str(exc), url).split())[:200]


def _has_schema(conn: Any) -> bool:
    return conn.execute("SELECT to_regclass('public.studies') IS NOT NULL").fetchone()[0]


@contextlib.contextmanager
def _advisory(conn: Any, key: int) -> Iterator[None]:
    conn.execute("SELECT pg_advisory_lock(%s)", (key,))
    try:
        yield
    finally:
        conn.execute("SELECT pg_advisory_unlock(%s)", (key,))


def _sqlite_path(url: str) -> Path | None:
    if url.startswith("sqlite:///"):
        rest = url[len("sqlite:///"):].split("?", 1)[0]
        return Path(rest) if rest and rest != ":memory:" else None
    return None


def _make_folder(path: Path, source: str, url: str) -> None:
    """Make the folder of a writer's storage file if missing, saying so in one line (log warning); a new
    file's folder that exists but cannot be written (read-only media, no permission) is refused before any
    work, as an --out folder is (`walktune.config.check_writable`)."""
    folder = path.parent
    if folder.is_dir():
        if not path.exists() and not os.access(folder, os.W_OK | os.X_OK):
            raise ConfigError(f"{source} = {redact(url)!r}: cannot write there ({folder} is not a writable"
                              " directory)")
        return
    try:
        folder.mkdir(parents=True)
    except FileExistsError:  # another worker made it meanwhile, or it is a file
        if folder.is_dir():
            return
        raise ConfigError(f"{source} = {redact(url)!r}: cannot create its folder: {folder} exists and is not a"
                          " folder") from None
    except OSError as exc:
        if is_no_room(exc):
            raise write_error(folder, exc) from None
        raise ConfigError(f"{source} = {redact(url)!r}: cannot create its folder {folder}:"
                          f" {exc.strerror or exc}") from None
    log.warning("made the folder %s for the storage %s", folder, redact(url))


def _missing(source: str, url: str) -> ConfigError:
    return ConfigError(f"{source} = {redact(url)!r}: no such storage (run `walktune tune STUDY.yaml` first)")


def open_storage(url: str | None = None, *, create: bool = True, source: str = "--storage", heartbeat: bool = False,
                 retry: bool = False) -> Any:
    """An Optuna storage for `url` (None: WALKTUNE_STORAGE, else DEFAULT_STORAGE).

    url: a path ending in '.log' (a journal file), 'postgresql://...',
    'sqlite:///FILE.db' or another database URL. create: a writer (makes the
    file and folder, repairs a torn journal tail, creates the database
    schema); with create=False a missing storage raises ConfigError and
    nothing is written (reading commands never create empty storages).
    source: names the option or field in errors. heartbeat (database
    storages): record heartbeats and fail stale trials; retry: re-queue a
    stale trial (RetryHeartbeatStaleTrialCallback).
    """
    url = storage_label(url)
    if is_journal(url):
        path = Path(url)
        if path.is_dir():
            raise ConfigError(f"{source} = {url!r}: is a directory, expected a journal file ending in .log")
        if not path.exists():
            if not create:
                raise _missing(source, url)
            _make_folder(path, source, url)
        elif create:
            journal.ensure_appendable(path)
        else:
            journal.ensure_readable(path)
        # imported here: it loads Optuna, which only this needs (start-up speed)
        from optuna.storages import JournalStorage

        from walktune.tuning.study_runtime.journal_backend import reader_backend, writer_backend

        try:  # a reader's backend never takes the write lock: nothing is written (read-only media work)
            return JournalStorage(writer_backend(path) if create else reader_backend(path))
        except WalktuneError:
            raise
        except Exception as exc:  # a record Optuna cannot replay (scan found none: a change since)
            raise ConfigError(f"{source} = {url!r}: unreadable journal: {' '.join(str(exc).split())[:200]}"
                              " (walktune storage check)") from None
    if "://" not in url:
        raise ConfigError(
            f"{source} = {redact(url)!r}: expected a path ending in .log (journal file) or a database URL such as"
            " postgresql://USER:PASS@HOST/DB or sqlite:///results/studies.db"
        )
    # imported here: it loads Optuna, which only this needs (start-up speed)
    import optuna

    kwargs: dict[str, Any] = {}
    if heartbeat:
        interval, grace = heartbeat_settings()
        kwargs.update(heartbeat_interval=interval, grace_period=grace)
        if retry:
            kwargs["heartbeat_stale_trial_callback"] = optuna.storages.RetryHeartbeatStaleTrialCallback(max_retry=3)
    shown = redact(url)
    if is_postgres(url):
        sa_url, libpq_url = _postgres_url(url, source)
        conn = _pg_connect(libpq_url, shown, source, url=url)
        if not create and not _has_schema(conn):
            raise ConfigError(f"{source} = {shown!r}: the database holds no studies (no Optuna schema yet:"
                              " walktune storage init URL, or walktune tune STUDY.yaml --storage URL)")
        engine = {"connect_args": {"connect_timeout": CONNECT_TIMEOUT}, "pool_pre_ping": True}
        try:
            with _advisory(conn, _SCHEMA_LOCK):  # one creator at a time: Optuna's table creation races a concurrent one
                return optuna.storages.RDBStorage(sa_url, engine_kwargs=engine, **kwargs)
        except Exception as exc:
            raise ConfigError(f"{source} = {shown!r}: cannot open: {_error_text(exc, url)}") from None
    sqlite = _sqlite_path(url)
    if sqlite is not None:
        if not sqlite.exists() and not create:
            raise _missing(source, url)
        _make_folder(sqlite, source, url)
    try:
        return optuna.storages.RDBStorage(url, **kwargs)
    except Exception as exc:  # bad URL, missing driver, unreachable server
        raise ConfigError(f"{source} = {shown!r}: cannot open: {_error_text(exc, url)}") from None


def init_storage(url: str | None, *, source: str = "URL") -> str:
    """Create an empty storage (journal file, or a database's Optuna schema) once; returns what it did."""
    url = storage_label(url)
    existed = os.path.exists(url) if is_journal(url) else None
    if is_postgres(url):
        sa_url, libpq_url = _postgres_url(url, source)
        existed = _has_schema(_pg_connect(libpq_url, redact(url), source, url=url))
    storage = open_storage(url, create=True, source=source)
    if is_journal(url):
        Path(url).touch()
    del storage
    if existed:
        return f"{redact(url)}: already initialized"
    return f"{redact(url)}: initialized (empty, ready for workers)"


@contextlib.contextmanager
def storage_lock(url: str | None) -> Iterator[None]:
    """Exclusive across processes (and machines, for PostgreSQL) while held (module docstring)."""
    url = storage_label(url)
    if is_postgres(url):
        _, libpq_url = _postgres_url(url, "--storage")
        with _advisory(_pg_connect(libpq_url, redact(url), "--storage", url=url), _CLAIM_LOCK):
            yield
        return

    if is_journal(url):
        _make_folder(Path(url), "--storage", url)
        lock_path = Path(url + ".walktune-lock")
    elif (sqlite := _sqlite_path(url)) is not None:
        _make_folder(sqlite, "--storage", url)
        lock_path = Path(os.fspath(sqlite) + ".walktune-lock")
    else:  # another database: this machine only, in the user's private folder
        lock_path = lock_path_for(url)
    with held(lock_path):
        yield


def trial_counts(url: str | None, study_id: int) -> dict[str, int] | None:
    """{state name: trials} of a study read directly from a PostgreSQL
    storage (one COUNT query, bypassing Optuna's trial cache, whose view of
    other workers' new trials can lag); None for other storages."""
    if not is_postgres(url):
        return None
    url = storage_label(url)
    _, libpq_url = _postgres_url(url, "--storage")
    rows = _pg_connect(libpq_url, redact(url), "--storage", url=url).execute(
        "SELECT state::text, count(*) FROM trials WHERE study_id = %s GROUP BY state", (study_id,)).fetchall()
    return {str(state): int(n) for state, n in rows}


def uncached(storage: Any) -> Any:
    """The storage past Optuna's _CachedStorage (database storages), so that
    a read under `storage_lock` sees every trial other workers created."""
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.storages._cached_storage import _CachedStorage

    return storage._backend if isinstance(storage, _CachedStorage) else storage
