"""The report of a set of episodes (what `walktune robustness` prints and
writes) and its survival plot.

`summarize` orders the finished episodes by index and condenses them: the
steps and the fall flag of each, the estimate of
`walktune.robustness.estimator` (fall rate per step with its exact 95 %
interval, MFPT and its 95 % lower bound), the causes of the failures with
their counts, and whether the run is complete (an interrupted run reports
the episodes that finished, marked incomplete: with several workers these
need not be the first ones, and short episodes finish first, so an
incomplete estimate leans towards falls).
"""
from __future__ import annotations

import os
from collections import Counter
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from walktune.robustness.episodes import EpisodeResult
from walktune.robustness.estimator import estimate_fall_rate
from walktune.plots import _figure, _save

__all__ = ["summarize", "survival_curve", "survival_plot", "format_summary"]


def summarize(results: Iterable[EpisodeResult], *, requested: int, settings: Mapping[str, Any] | None = None,
              wall_time: float | None = None) -> dict[str, Any]:
    """One plain-data report (module docstring). requested: the episodes
    asked for (complete when all of them finished); settings: the run's
    inputs, copied first (gains, terrain, robot, seed, ...); wall_time: s."""
    everything = sorted(results, key=lambda r: r.index)
    errors = [r for r in everything if r.cause.startswith("error")]  # not physics: never a fall
    done = [r for r in everything if not r.cause.startswith("error")]
    est = estimate_fall_rate([r.steps for r in done], [r.fell for r in done])
    causes = Counter(r.cause for r in done if r.fell)
    out: dict[str, Any] = dict(settings or {})
    out.update({
        "complete": len(everything) == requested,
        "errors": {str(r.index): r.cause for r in errors},
        "episodes_requested": int(requested),
        "episodes_done": len(done),
        "episode_index": [r.index for r in done],
        "steps": [r.steps for r in done],
        "fell": [r.fell for r in done],
        "falls": est.falls,
    })
    out.update({k: v for k, v in est.as_dict().items() if k not in ("episodes", "falls")})
    out["causes"] = dict(sorted(causes.items(), key=lambda kv: (-kv[1], kv[0])))
    out["walked_s"] = float(sum(r.t_end for r in done))
    if wall_time is not None:
        out["wall_time"] = float(wall_time)
    return out


def survival_curve(steps: Iterable[int], fell: Iterable[bool]) -> tuple[np.ndarray, np.ndarray]:
    """(s, S(s)): the fraction of the episodes still walking after s steps,
    s = 0 .. max steps (every episode is censored at the same K, so the
    Kaplan-Meier estimate is the plain fraction)."""
    n = np.asarray(list(steps), dtype=int)
    f = np.asarray(list(fell), dtype=bool)
    if n.size == 0:
        return np.zeros(1, dtype=int), np.ones(1)
    s = np.arange(int(n.max()) + 1)
    fall_at = n[f]  # an episode that fell after n completed steps stops walking at step n + 1
    alive = 1.0 - np.searchsorted(np.sort(fall_at), s, side="left") / n.size
    return s, alive


def survival_plot(report: Mapping[str, Any], path: str | os.PathLike) -> Path:
    """The survival plot of a report: the fraction still walking against
    steps, and the geometric model (1 - fall_rate)^s of the estimate."""
    s, alive = survival_curve(report["steps"], report["fell"])
    fig = _figure((6.0, 4.0))
    ax = fig.add_subplot(1, 1, 1)
    ax.step(s, alive, where="post", label=f"episodes ({report['episodes_done']})", color="tab:blue")
    rate = report.get("fall_rate")
    if rate:
        ax.plot(s, (1.0 - rate) ** s, "--", color="tab:orange", label=f"geometric, MFPT {1 / rate:.3g} steps")
    ax.set_xlabel("steps")
    ax.set_ylabel("fraction still walking")
    ax.set_ylim(0.0, 1.05)
    title = f"{report.get('gains', '')} on {report.get('terrain', '')}"
    if not report.get("complete", True):
        title += " (incomplete)"
    ax.set_title(title)
    ax.legend(loc="lower left")
    ax.grid(True, alpha=0.3)
    return _save(fig, path, dpi=100)


def _num(x: Any, fmt: str = ".4g") -> str:
    return "unbounded" if x is None else format(x, fmt)


def format_summary(report: Mapping[str, Any]) -> str:
    """A few lines of text of a report."""
    lo, hi = report["fall_rate_ci95"]
    robot = report.get("robot") or "none (the paper's perfect controller)"
    start = {"walking": "walking start (the gait settled from ", "rest": "rest at "}.get(report.get("start", ""), "")
    lines = [
        f"{report.get('gains', '')} from {start}{report.get('initial', '')}{')' if start.startswith('w') else ''} on {report.get('terrain', '')}, robot"
        f" {robot}" + (f", friction mu {report['friction']:g}" if report.get("friction") else "")
        + f", seed {report.get('seed', '')}:"
        f" {report['episodes_done']} of {report['episodes_requested']} episodes of at most"
        f" {report.get('max_steps', '')} steps" + ("" if report["complete"] else " (INCOMPLETE: interrupted)"),
        f"  steps: {report['steps_total']} walked, {report['falls']} falls",
        f"  fall rate: {_num(report['fall_rate'])} per step, 95 % interval [{_num(lo)}, {_num(hi)}]"
        " (Clopper-Pearson)",
        f"  MFPT: {_num(report['mfpt'])} steps, 95 % lower bound {_num(report['mfpt_lower95'])} steps",
    ]
    if report.get("randomised") is False:
        lines.append("  note: nothing was randomised, every episode is the same walk (the bounds assume independent"
                     " episodes)")
    if report.get("errors"):
        lines.append(f"  ERRORS (left out of the estimate): {len(report['errors'])} episodes raised, e.g."
                     f" {next(iter(report['errors'].values()))}")
    if report["causes"]:
        lines.append("  causes: " + "; ".join(f"{c} ({n})" for c, n in report["causes"].items()))
    return "\n".join(lines)
