"""What the benchmarks share: the machine's load beside every figure, and a
command's median times after a warm-up (wall and this process's CPU).

Imported by the scripts beside it (`python bench/NAME.py` puts this folder
first on sys.path)."""
from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable
from typing import Any

__all__ = ["load_average", "median_times"]


def load_average() -> str:
    """The load average over 1, 5 and 15 minutes, as printed beside a figure."""
    try:
        return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
    except OSError:
        return "load average unknown"


def median_times(fn: Callable[[], Any], repeat: int) -> tuple[float, float, Any]:
    """(wall s, CPU s, the last result): the medians of `repeat` calls of fn after one warm-up call (which loads,
    or on a new machine compiles, the kernels)."""
    fn()
    walls, cpus = [], []
    out = None
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), out
