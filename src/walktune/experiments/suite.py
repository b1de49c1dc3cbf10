"""All experiments together (`walktune reproduce`): settings, the run, the files.

`reproduce(settings, out)` runs the selected experiments in the selected
modes, draws their figures into `out` and writes `out/REPORT.md` and
`out/summary.json` (`walktune.experiments.report`).
"""
from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from walktune.batch.runner import RolloutSummary, default_biped
from walktune.config.fields import did_you_mean
from walktune.experiments import figures as F
from walktune.experiments.names import EXPERIMENTS, MODES
from walktune.experiments.pushes import PAPER_PUSH_TIMES, run_pushes
from walktune.experiments.report import write_report
from walktune.experiments.slopes import run_slopes
from walktune.experiments.speed_range import DEFAULT_SWEEPS, QUICK_SWEEPS, Sweep, run_speed_range
from walktune.experiments.speeds import run_speeds
from walktune.experiments.table3 import run_table3
from walktune.experiments.uncertainty import run_uncertainty
from walktune.sim.status import Status

log = logging.getLogger(__name__)

__all__ = ["Settings", "Reproduction", "reproduce", "parse_only", "parse_modes"]


@dataclass(frozen=True)
class Settings:
    """What to run. only: experiment names; modes: actuation modes;
    durations in s; push_times: gait -> s; trials, sigma, seed: the
    uncertainty experiment; sweeps: the speed range's grids; workers:
    processes; quick: a smoke run (short horizons, not the paper's
    experiments); figures: draw the PNGs."""

    only: tuple[str, ...] = EXPERIMENTS
    modes: tuple[str, ...] = MODES
    gait_duration: float = 10.0
    push_duration: float = 25.0
    push_window: float = 10.0
    push_times: dict[str, float] = field(default_factory=lambda: dict(PAPER_PUSH_TIMES))
    trials: int = 100
    sigma: float = 0.1
    seed: int = 0
    uncertainty_duration: float = 10.0
    sweeps: tuple[Sweep, ...] = DEFAULT_SWEEPS
    sweep_duration: float = 10.0
    workers: int = 2
    quick: bool = False
    figures: bool = True

    @classmethod
    def quick_settings(cls, **kwargs: Any) -> Settings:
        """Short horizons for a smoke test: 2 s gaits, pushes at 1 s in 3 s
        runs (recovery judged on the last 1.5 s), 3 uncertainty runs of 2 s,
        a two-point sweep."""
        base = cls(gait_duration=2.0, push_duration=3.0, push_window=1.5,
                   push_times={g: 1.0 for g in PAPER_PUSH_TIMES}, trials=3, uncertainty_duration=2.0,
                   sweeps=QUICK_SWEEPS, sweep_duration=2.0, quick=True)
        return replace(base, **kwargs)


@dataclass
class Reproduction:
    """The results of the experiments that ran, by name in EXPERIMENTS (also
    read as attributes: `rep.speeds`, None for one that did not run), the
    figures written, the settings and the wall time per experiment (s)."""

    settings: Settings
    results: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, list[Path]] = field(default_factory=dict)
    wall: dict[str, float] = field(default_factory=dict)

    def __getattr__(self, name: str) -> Any:
        if name in EXPERIMENTS:
            return self.results.get(name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    def raised(self) -> list[tuple[str, RolloutSummary]]:
        """(experiment, summary) of every rollout that raised (status 'error'), found anywhere in the
        results: an exception is not physics, so the verdict it entered as a fall is not to be trusted
        (`walktune reproduce` exits 1 naming the first)."""
        out: list[tuple[str, RolloutSummary]] = []
        for name, result in self.results.items():
            out += [(name, s) for s in _summaries(result, set()) if s.status == Status.ERROR]
        return out


def _summaries(obj: Any, seen: set[int]) -> Iterator[RolloutSummary]:
    """The RolloutSummary objects inside `obj` (dataclass fields, dict values, list and tuple items), each once."""
    if id(obj) in seen:
        return
    seen.add(id(obj))
    if isinstance(obj, RolloutSummary):
        yield obj
    elif dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        for f in dataclasses.fields(obj):
            yield from _summaries(getattr(obj, f.name), seen)
    elif isinstance(obj, dict):
        for value in obj.values():
            yield from _summaries(value, seen)
    elif isinstance(obj, (list, tuple)):
        for item in obj:
            yield from _summaries(item, seen)


def parse_only(text: str | None) -> tuple[str, ...]:
    """'speeds,pushes' -> the names in EXPERIMENTS order; ValueError names unknown ones."""
    if text is None or not text.strip():
        return EXPERIMENTS
    names = [n.strip() for n in text.split(",") if n.strip()]
    bad = [n for n in names if n not in EXPERIMENTS]
    if bad:
        raise ValueError(f"unknown experiment {', '.join(repr(b) for b in bad)} (known: {', '.join(EXPERIMENTS)})"
                         + did_you_mean(bad[0], EXPERIMENTS))
    return tuple(n for n in EXPERIMENTS if n in names)


def parse_modes(text: str | None) -> tuple[str, ...]:
    """'ideal,joints' -> modes in the given order, no repeats; ValueError for others."""
    if text is None or not text.strip():
        return MODES
    names = list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))
    bad = [n for n in names if n not in MODES]
    if bad or not names:
        raise ValueError(f"unknown mode {', '.join(repr(b) for b in bad)} (known: {', '.join(MODES)})"
                         + (did_you_mean(bad[0], MODES) if bad else ""))
    return tuple(names)


def run_experiments(settings: Settings, progress: bool = False, figures_dir: Path | None = None) -> Reproduction:
    """Run the selected experiments (and draw their figures into figures_dir
    when given and settings.figures)."""
    s = settings
    rep = Reproduction(settings=s)
    biped = default_biped()
    draw = figures_dir is not None and s.figures
    for name in s.only:
        t0 = time.perf_counter()
        log.info("experiment %s", name)
        if name == "speeds":
            rep.results[name] = run_speeds(s.modes, s.gait_duration, s.workers, progress)
            if draw:
                rep.figures[name] = F.speeds_figures(rep.speeds, figures_dir, biped)
        elif name == "table3":
            rep.results[name] = run_table3(s.modes, s.gait_duration, s.workers, progress)
            if draw:
                rep.figures[name] = F.table3_figures(rep.table3, figures_dir, biped)
        elif name == "pushes":
            rep.results[name] = run_pushes(s.modes, s.push_duration, s.push_window, s.workers, progress, s.push_times)
            if draw:
                rep.figures[name] = F.pushes_figures(rep.pushes, figures_dir)
        elif name == "uncertainty":
            rep.results[name] = run_uncertainty(s.trials, s.sigma, s.seed, s.modes, "normal", s.uncertainty_duration,
                                                 s.workers, progress)
            if draw:
                rep.figures[name] = F.uncertainty_figures(rep.uncertainty, figures_dir)
        elif name == "slopes":
            rep.results[name] = run_slopes(s.modes, s.gait_duration, s.workers, progress)
            if draw:
                rep.figures[name] = F.slopes_figures(rep.slopes, figures_dir, biped)
        elif name == "speed_range":
            rep.results[name] = run_speed_range(s.modes, s.sweeps, "normal", s.sweep_duration, s.workers, progress)
        rep.wall[name] = time.perf_counter() - t0
    return rep


def reproduce(settings: Settings, out: str | Path, progress: bool = False) -> tuple[Reproduction, Path]:
    """Run, draw, and write out/REPORT.md and out/summary.json; returns (the
    results, the report's path)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rep = run_experiments(settings, progress=progress, figures_dir=out)
    return rep, write_report(rep, out)
