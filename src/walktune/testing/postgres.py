"""A throw-away PostgreSQL cluster for tests: initdb in a temporary folder,
a server on 127.0.0.1 on a free port, stopped and removed at the end.

PostgreSQL refuses to run as root: as root the server runs as the
unprivileged user ``postgres`` (created if missing) through ``runuser``.
The superuser is `USER` with password `PASSWORD` (scram-sha-256 over TCP),
so wrong passwords are really refused. Nothing is skipped: a server that
cannot start raises RuntimeError with the reason (and the server's log).
"""
from __future__ import annotations

import glob
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
import time
import uuid
from pathlib import Path

__all__ = ["PASSWORD", "USER", "PostgresServer", "find_bin"]

USER = "walktune"
PASSWORD = "s3cret-test"
_RUN_AS = "postgres"


def find_bin(name: str) -> str:
    """The path of a PostgreSQL program (PATH, else /usr/lib/postgresql/*/bin)."""
    found = shutil.which(name) or next(iter(sorted(glob.glob(f"/usr/lib/postgresql/*/bin/{name}"), reverse=True)),
                                       None)
    if found is None:
        raise RuntimeError(f"PostgreSQL's {name} not found: apt-get install -y postgresql")
    return found


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class PostgresServer:
    """A running throw-away server; use as a context manager.

    url(db): 'postgresql://walktune:PASSWORD@127.0.0.1:PORT/db';
    create_database(): a new empty database's name.
    """

    def __init__(self) -> None:
        self.root = Path(tempfile.mkdtemp(prefix="walktune-pg-"))
        self.data = self.root / "data"
        self.port = _free_port()
        self._prefix: list[str] = []
        self.started = False

    def _run(self, args: list[str], timeout: float = 120) -> subprocess.CompletedProcess:
        run = subprocess.run(self._prefix + args, capture_output=True, text=True, timeout=timeout)
        if run.returncode != 0:
            log = self.root / "server.log"
            tail = log.read_text()[-2000:] if log.exists() else ""
            raise RuntimeError(f"{' '.join(args[:2])} failed ({run.returncode}): {run.stderr.strip()[-1500:]}"
                               f"\n{tail}")
        return run

    def start(self) -> PostgresServer:
        if os.geteuid() == 0:
            try:
                pwd.getpwnam(_RUN_AS)
            except KeyError:
                subprocess.run(["useradd", "--system", "--no-create-home", _RUN_AS], check=True,
                               capture_output=True)
            shutil.chown(self.root, _RUN_AS)
            self._prefix = ["runuser", "-u", _RUN_AS, "--"]
        pwfile = self.root / "pw"
        pwfile.write_text(PASSWORD + "\n")
        if self._prefix:
            shutil.chown(pwfile, _RUN_AS)
        self._run([find_bin("initdb"), "-D", str(self.data), "-U", USER, f"--pwfile={pwfile}",
                   "--auth-host=scram-sha-256", "--auth-local=trust", "-E", "UTF8", "--no-sync"])
        self._run([find_bin("pg_ctl"), "-D", str(self.data), "-l", str(self.root / "server.log"), "-w", "-t", "60",
                   "-o", f"-h 127.0.0.1 -p {self.port} -k {self.root} -c fsync=off -c max_connections=200",
                   "start"])
        self.started = True
        return self

    def stop(self) -> None:
        try:
            if self.started:
                subprocess.run(self._prefix + [find_bin("pg_ctl"), "-D", str(self.data), "-m", "immediate", "-w",
                                               "stop"], capture_output=True, timeout=60)
                self.started = False
        finally:
            shutil.rmtree(self.root, ignore_errors=True)

    def url(self, db: str, password: str = PASSWORD) -> str:
        return f"postgresql://{USER}:{password}@127.0.0.1:{self.port}/{db}"

    def create_database(self) -> str:
        # deferred: psycopg is the optional `postgres` extra; only a test with a server needs it
        import psycopg

        name = "t_" + uuid.uuid4().hex[:12]
        with psycopg.connect(self.url("postgres"), autocommit=True) as conn:
            conn.execute(f'CREATE DATABASE "{name}"')
        return name

    def __enter__(self) -> PostgresServer:
        try:
            return self.start()
        except BaseException:
            self.stop()
            raise

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def wait_ready(self, timeout: float = 30) -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with socket.socket() as s:
                if s.connect_ex(("127.0.0.1", self.port)) == 0:
                    return
            time.sleep(0.1)
        raise RuntimeError("the server does not accept connections")
