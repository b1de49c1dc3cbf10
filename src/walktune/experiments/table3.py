"""Experiment 2 (Fig. 10): Table III's walking style from fig4, 10 s; the paper: 0.97 m/s."""
from __future__ import annotations

from collections.abc import Sequence

from walktune.experiments.gaits import TABLE3_GAIT
from walktune.experiments.speeds import GaitsResult, run_gaits

__all__ = ["run_table3"]


def run_table3(modes: Sequence[str] = ("ideal", "joints"), duration: float = 10.0, workers: int = 1,
               progress: bool = False) -> GaitsResult:
    """Table III from fig4 in each mode (a GaitsResult with one gait, key 'table3')."""
    return run_gaits("table3", (TABLE3_GAIT,), modes, duration, workers, progress)
