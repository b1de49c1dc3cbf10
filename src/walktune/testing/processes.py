"""Real `walktune` processes for the tests of signals, crashes and shared
storages: a CLI launched as its own Python process, and a polling wait.

The tests of reliability (tests/test_tuning_reliability.py) and of studies on
PostgreSQL (tests/test_tuning_postgres.py) send real signals to these
processes. They run `walktune` on the fake rollout (`walktune.testing.cli`),
slowed by `delay` seconds per rollout so a signal lands mid-trial.
"""
from __future__ import annotations

import subprocess
import sys
import time
from typing import Any
from collections.abc import Callable, Iterable

__all__ = ["CLI", "start_cli", "wait_for"]

#: The `walktune` entry point on the fake rollout (`walktune.testing.cli`), as a `python -c` program.
CLI = "import sys; from walktune.testing.cli import main; sys.exit(main(sys.argv[1:]))"


def start_cli(args: Iterable[Any], *, delay: float | None = None, **popen_kwargs: Any) -> subprocess.Popen:
    """Start `walktune ARGS...` on the fake rollout as a new process (text
    pipes for stdout and stderr). `delay`: seconds each fake rollout takes;
    `popen_kwargs` go to `subprocess.Popen` (e.g. start_new_session)."""
    head = ["--fake-delay", str(delay)] if delay is not None else []
    return subprocess.Popen([sys.executable, "-c", CLI, *head, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **popen_kwargs)


def wait_for(predicate: Callable[[], bool], *, timeout: float = 60.0, what: str = "condition",
             poll: float = 0.05) -> None:
    """Poll `predicate()` every `poll` s until it is true; AssertionError
    naming `what` after `timeout` s."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(poll)
    raise AssertionError(f"timed out waiting for {what}")
