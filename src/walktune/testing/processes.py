"""Real `walktune` processes for the tests of signals, crashes and shared
storages: a CLI launched as its own Python process, and a polling wait.

The tests of reliability (tests/test_tuning_reliability.py) and of studies on
PostgreSQL (tests/test_tuning_postgres.py) send real signals to these
processes; the rollouts are the fake one when WALKTUNE_FAKE_ROLLOUT=1 is in
the environment, slowed by `delay` seconds per rollout so a signal lands
mid-trial.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from typing import Any, Callable, Iterable

from walktune.testing.fake import DELAY_ENV

__all__ = ["CLI", "start_cli", "wait_for"]

#: The `walktune` entry point, as a `python -c` program.
CLI = "import sys; from walktune.cli import main; sys.exit(main(sys.argv[1:]))"


def start_cli(args: Iterable[Any], *, delay: float | None = None, **popen_kwargs: Any) -> subprocess.Popen:
    """Start `walktune ARGS...` as a new process (text pipes for stdout and
    stderr). `delay`: seconds each fake rollout sleeps (WALKTUNE_FAKE_DELAY);
    `popen_kwargs` go to `subprocess.Popen` (e.g. start_new_session)."""
    env = dict(os.environ)
    if delay is not None:
        env[DELAY_ENV] = str(delay)
    return subprocess.Popen([sys.executable, "-c", CLI, *map(str, args)], env=env, stdout=subprocess.PIPE,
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
