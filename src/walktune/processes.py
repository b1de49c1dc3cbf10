"""How many worker processes a command may start.

Every worker runs CPU-bound rollouts, so more processes than a few per CPU
only share the same cores (and each holds its own compiled kernels and
Python heap): ``tune --workers 1000`` had 113 processes after 30 s for 2
trials. MAX_PER_CPU workers per CPU of this machine is the bound, checked
before any process starts.
"""
from __future__ import annotations

import os

__all__ = ["MAX_PER_CPU", "max_workers", "workers_problem"]

#: worker processes per CPU of this machine
MAX_PER_CPU = 4


def max_workers() -> int:
    """The most worker processes a command starts here: MAX_PER_CPU x the
    CPUs this process may run on (at least MAX_PER_CPU)."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cpus = os.cpu_count() or 1
    return MAX_PER_CPU * max(1, cpus)


def workers_problem(workers: int) -> str | None:
    """What is wrong with `workers` processes, or None."""
    if workers < 1:
        return "expected a whole number >= 1"
    limit = max_workers()
    if workers > limit:
        return (f"more worker processes than this machine runs usefully (at most {limit}: {MAX_PER_CPU} per CPU;"
                " the rollouts are CPU-bound)")
    return None
