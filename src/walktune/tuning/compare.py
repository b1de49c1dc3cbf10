"""Comparing gain sets side by side on the same scenarios.

Each gain set is rolled out on every scenario (`run_scenario`, the same
rollout and scoring as the tuning studies) and summarized: per scenario the
status, speed, cot_positive and double support; overall the falls, the
pushes survived and the aggregate scores of `evaluate.aggregate`. The
forward velocity of the torso CoM (qdot[:, 0]) of every gain set is kept
for overlaid plots (one per scenario, like the paper's Fig. 7).

With `stability=True` each gain set also gets floquet_max and its forward
and backward push margins (`walktune.stability.scores`, on the first
scenario without pushes; about half a minute per gain set, hence opt-in:
`walktune compare --stability`).

The paper's push experiments (Fig. 11): +-200 N for 0.2 s on the torso CoM,
at 4 s from fig4, 5.1 s from fig5 and 5.8 s from fig6.
"""
from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from walktune.errors import ConfigError
from walktune.plots import time_series
from walktune.sim.result import Push
from walktune.tuning.evaluate import (
    Evaluation,
    Rollout,
    Scenario,
    aggregate,
    run_scenario,
    stability_of,
    stability_scenario,
)
from walktune.plant.variant import Actuation

__all__ = [
    "GainSetRun",
    "PAPER_PUSH_TIMES",
    "comparison_json",
    "comparison_rows",
    "comparison_scenarios",
    "format_comparison",
    "plot_velocities",
    "run_comparison",
]

#: Start of the pushes of Fig. 11 by initial state, s.
PAPER_PUSH_TIMES = {"fig4": 4.0, "fig5": 5.1, "fig6": 5.8}
#: Force (N) and duration (s) of the paper's pushes.
PUSH_FORCE, PUSH_DURATION = 200.0, 0.2


@dataclass(frozen=True)
class GainSetRun:
    """One gain set's rollouts: label, evaluation (per-scenario metrics and
    aggregates), traces {scenario name: (t (N,) s, forward velocity (N,) m/s)};
    target_speed: m/s, the speed that the summary's speed_error is measured
    from (None: no target, speed_error 0)."""

    label: str
    evaluation: Evaluation
    traces: dict[str, tuple[np.ndarray, np.ndarray]]
    stability: dict[str, float | None] | None = None
    target_speed: float | None = None

    def summary(self, scenarios: Sequence[Scenario]) -> dict[str, Any]:
        """falls, pushes survived, walked, the aggregate scores (with their
        penalties, as a study sees them) and 'stride_spread_walked', the mean
        measured limit-cycle spread over the scenarios that walked (None if
        none walked or none could be measured); with stability, floquet_max,
        push_forward and push_backward (N)."""
        rows = self.evaluation.scenarios
        pushed = [r for r, s in zip(rows, scenarios) if s.has_push]
        spreads = [r["stride_spread"] for r in rows if r["walked"] and r.get("stride_spread") is not None]
        return {
            "walked": sum(r["walked"] for r in rows),
            "scenarios": len(rows),
            "falls": self.evaluation.falls,
            "pushes_survived": sum(r["walked"] for r in pushed),
            "pushes": len(pushed),
            **self.evaluation.scores(),
            "stride_spread_walked": sum(spreads) / len(spreads) if spreads else None,
            **(dict(self.stability) if self.stability else {}),
        }


def comparison_scenarios(initials: Sequence[str] = ("fig4", "fig5", "fig6"), *, pushes: bool = False,
                         duration: float = 10.0, actuation: str | None = None,
                         terrain: str = "", robot=None, friction: float | None = None) -> tuple[Scenario, ...]:
    """A walk of `duration` s from each initial state and, with `pushes`, the
    paper's forward and backward pushes from each (module docstring), on the
    terrain spec `terrain` ('' flat; `walktune.ground.parse_terrain`); robot:
    the `walktune.robot.RobotProfile` they run on (None: the paper's world);
    friction: the feet's Coulomb coefficient (None: the robot's friction_mu, else no slip)."""
    out = []
    for name in initials:
        out.append(Scenario(name, duration, actuation=actuation, terrain=terrain, robot=robot, friction=friction))
        if pushes:
            at = PAPER_PUSH_TIMES.get(name, 4.0)
            if at + PUSH_DURATION >= duration:
                raise ConfigError(f"--duration {duration:g}: too short for the push at {at:g} s from {name}")
            for force in (PUSH_FORCE, -PUSH_FORCE):
                out.append(Scenario(name, duration, pushes=(Push(at, PUSH_DURATION, force),), actuation=actuation,
                                    terrain=terrain, robot=robot, friction=friction))
    return tuple(out)


def run_comparison(
    gain_sets: Sequence[tuple[str, Any]],
    scenarios: Sequence[Scenario],
    *,
    actuation: Actuation = Actuation.JOINTS,
    target_speed: float | None = None,
    rollout: Rollout | None = None,
    biped: Any = None,
    stability: bool = False,
) -> list[GainSetRun]:
    """Roll out every (label, Gains) on every scenario; with stability, also
    floquet_max and the push margins (module docstring)."""
    runs = []
    for label, gains in gain_sets:
        rows, traces, results = [], {}, []
        for sc in scenarios:
            metrics, result = run_scenario(gains, sc, biped=biped, actuation=actuation, rollout=rollout)
            rows.append(metrics)
            results.append(result)
            if result is not None and len(result.t):
                traces[sc.name] = (np.asarray(result.t, float), np.asarray(result.qdot, float)[:, 0])
        extra = None
        if stability:
            i = stability_scenario(scenarios)
            got = stability_of(gains, scenarios[i], results[i], rows[i], biped=biped,
                               actuation=scenarios[i].actuation or actuation, names=("floquet_max", "push_margin"),
                               rollout=rollout)
            extra = {"floquet_max": got.get("floquet_max"), "push_forward": got.get("push_forward"),
                     "push_backward": got.get("push_backward")}
        runs.append(GainSetRun(label, aggregate(rows, target_speed=target_speed), traces, extra, target_speed))
    return runs


def _num(x: Any, fmt: str = ".3f") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _status(row: dict) -> str:
    return row["status"] if row["walked"] else f"{row['status']}@{row['t_end']:.1f}s"


def format_comparison(runs: Sequence[GainSetRun], scenarios: Sequence[Scenario]) -> str:
    """A side-by-side text table: one column per gain set."""
    header, lines = comparison_rows(runs, scenarios)
    widths = [max(len(row[j]) for row in [header] + lines) for j in range(len(header))]
    fmt = lambda row: "  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip()  # noqa: E731
    return "\n".join([fmt(header), fmt(["-" * w for w in widths])] + [fmt(r) for r in lines])


def comparison_rows(runs: Sequence[GainSetRun], scenarios: Sequence[Scenario]) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the side-by-side table, as text cells: scenario,
    metric, then one cell per gain set (`format_comparison`, the report's table)."""
    header = ["scenario", "metric"] + [r.label for r in runs]
    lines: list[list[str]] = []
    for i, sc in enumerate(scenarios):
        cells = [r.evaluation.scenarios[i] for r in runs]
        lines.append([sc.name, "status"] + [_status(c) for c in cells])
        lines.append(["", "speed (m/s)"] + [_num(c.get("speed")) for c in cells])
        lines.append(["", "cot_positive"] + [_num(c.get("cot_positive")) for c in cells])
        lines.append(["", "double support"] + [_num(c.get("double_support")) for c in cells])
        if any("slip_distance" in c for c in cells):  # a scenario with Coulomb friction
            lines.append(["", "slip, both feet (m)"] + [_num(c.get("slip_distance"), ".3f") for c in cells])
    sums = [r.summary(scenarios) for r in runs]
    lines.append(["summary", "walked"] + [f"{s['walked']}/{s['scenarios']}" for s in sums])
    lines.append(["", "falls"] + [str(s["falls"]) for s in sums])
    if any(s["pushes"] for s in sums):
        lines.append(["", "pushes survived"] + [f"{s['pushes_survived']}/{s['pushes']}" for s in sums])
    lines.append(["", "mean speed (walked)"] + [_num(s["speed"]) if s["walked"] else "-" for s in sums])
    lines.append(["", "mean cot (walked)"] + [_num(s["cot"]) if s["walked"] else "-" for s in sums])
    targets = {r.target_speed for r in runs if r.target_speed is not None}
    if targets:  # evaluate.aggregate: mean |v - V| over all scenarios, a fall counting as |V|
        target = f"{targets.pop():g}" if len(targets) == 1 else "V"
        lines.append(["", f"speed error from {target} (m/s)"] + [_num(s["speed_error"]) for s in sums])
    lines.append(["", "stride spread (walked)"] + [_num(s["stride_spread_walked"], ".3g") for s in sums])
    if any(r.stability for r in runs):
        lines.append(["", "floquet_max"] + [_num(s.get("floquet_max"), ".3f") for s in sums])
        lines.append(["", "push margin fwd (N)"] + [_num(s.get("push_forward"), ".0f") for s in sums])
        lines.append(["", "push margin bwd (N)"] + [_num(s.get("push_backward"), ".0f") for s in sums])
    return header, lines


def comparison_json(runs: Sequence[GainSetRun], scenarios: Sequence[Scenario]) -> dict[str, Any]:
    """Plain data of a comparison: scenarios, and per gain set the summary
    and the per-scenario metrics."""
    return {
        "scenarios": [s.to_dict() for s in scenarios],
        "gain_sets": [
            {"label": r.label, "summary": r.summary(scenarios), "scenarios": list(r.evaluation.scenarios)}
            for r in runs
        ],
    }


def plot_velocities(runs: Sequence[GainSetRun], scenarios: Sequence[Scenario],
                    out_dir: str | os.PathLike) -> list[Path]:
    """One PNG per scenario, forward velocity of the torso CoM of every gain
    set overlaid: OUT_DIR/velocity_<scenario>.png. Returns the paths."""
    paths = []
    for sc in scenarios:
        series = {r.label: r.traces[sc.name] for r in runs if sc.name in r.traces}
        safe = "".join(c if c.isalnum() or c in "+-_." else "_" for c in sc.name)
        paths.append(time_series(Path(out_dir) / f"velocity_{safe}.png", series, "forward velocity (m/s)",
                                 title=f"{sc.name}: torso CoM forward velocity"))
    return paths
