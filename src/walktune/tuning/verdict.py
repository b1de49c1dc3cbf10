"""The verdict on an exported gain set: does it walk from the paper's three starts, on a limit cycle?

A study scores its trials on its own scenarios (the quickstart's used to be
one 8 s walk from fig4), so its best trial may still fall from another start.
`export_verdict` simulates the set 10 s from each of fig4, fig5 and fig6 (in
the study's actuation mode, under its robot profile if it has one; about 1 s
of CPU) and reads each walk's
`stride_spread` (the mean change of the state between successive heel strikes
of the same leg over 5-10 s, Fig. 7's window; `walktune.sim.metrics`): a walk whose
spread is at most STRIDE_SPREAD_LIMIT is on a limit cycle, the bound of the
project's studies (studies/efficient_walking_cmaes.yaml; Table II in `ideal`:
0.002). `format_verdict` is its one line.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from walktune.plant.variant import Actuation
from walktune.tuning.evaluate import Scenario, evaluate

__all__ = ["STRIDE_SPREAD_LIMIT", "VERDICT_DURATION", "VERDICT_STARTS", "Verdict", "export_verdict", "format_verdict"]

#: The limit-cycle bound on stride_spread used by the project's studies.
STRIDE_SPREAD_LIMIT = 0.5
#: The paper's three starts and the length of each verdict walk, s.
VERDICT_STARTS = ("fig4", "fig5", "fig6")
VERDICT_DURATION = 10.0


@dataclass(frozen=True)
class Verdict:
    """actuation: the mode simulated; walked: the starts walked to the end; ended: {start: (status, t_end s)}
    of the others; stride_spread: the largest stride_spread of the walks (None when none walked); speeds:
    m/s, (slowest, fastest) mean speed of the walks (None when none walked); robot: the name of the robot
    profile simulated (None: the paper's world)."""

    actuation: str
    walked: tuple[str, ...]
    ended: dict[str, tuple[str, float]]
    stride_spread: float | None
    speeds: tuple[float, float] | None = None
    robot: str | None = None

    @property
    def walks_everywhere(self) -> bool:
        return not self.ended

    @property
    def limit_cycle(self) -> bool:
        return self.stride_spread is not None and self.stride_spread <= STRIDE_SPREAD_LIMIT


def export_verdict(gains: Any, *, actuation: str, robot: Any = None, rollout: Any = None) -> Verdict:
    """Simulate `gains` (a `walktune.Gains`) VERDICT_DURATION s from each of VERDICT_STARTS in `actuation`
    ('joints' | 'ideal'), under `robot` (a `walktune.robot.RobotProfile`, e.g. the study's; None: the
    paper's world); rollout: as for `walktune.tuning.evaluate.evaluate` (None: the configured one)."""
    scenarios = [Scenario(start, VERDICT_DURATION, robot=robot) for start in VERDICT_STARTS]
    rows = evaluate(gains, scenarios, actuation=Actuation(actuation), rollout=rollout).scenarios
    walked = tuple(s for s, row in zip(VERDICT_STARTS, rows) if row["walked"])
    ended = {s: (row["status"], float(row["t_end"])) for s, row in zip(VERDICT_STARTS, rows) if not row["walked"]}
    spreads = _finite(row.get("stride_spread") for row in rows if row["walked"])
    speeds = _finite(row.get("speed") for row in rows if row["walked"])
    return Verdict(actuation=actuation, walked=walked, ended=ended, stride_spread=max(spreads) if spreads else None,
                   speeds=(min(speeds), max(speeds)) if speeds else None,
                   robot=robot.name if robot is not None else None)


def _finite(values) -> list[float]:
    return [float(x) for x in values if x is not None and math.isfinite(x)]


def format_verdict(verdict: Verdict) -> str:
    """One line: where it walks (and how fast), where it does not, and whether it is on a limit cycle;
    "verdict: WEAK: ..." unless it walks from every start on a limit cycle."""
    walks = (f"walks {VERDICT_DURATION:g} s from {', '.join(verdict.walked)}" if verdict.walked
             else f"walks from none of {', '.join(VERDICT_STARTS)}")
    parts = [f"{walks} in {verdict.actuation}" + (f" under robot {verdict.robot}" if verdict.robot else "")]
    if verdict.speeds is not None:
        low, high = verdict.speeds
        parts.append(f" at {low:.3f} m/s" if f"{low:.3f}" == f"{high:.3f}" else f" at {low:.3f}-{high:.3f} m/s")
    if verdict.ended:
        parts.append("; " + ", ".join(f"{status} from {start} at {t:.2f} s" if status != "stalled"
                                      else f"stalls from {start}" for start, (status, t) in verdict.ended.items()))
    if verdict.stride_spread is not None:
        bound = (f"<= {STRIDE_SPREAD_LIMIT:g}: a limit cycle" if verdict.limit_cycle
                 else f"above {STRIDE_SPREAD_LIMIT:g}: not a limit cycle")
        parts.append(f"; stride_spread {verdict.stride_spread:.3g} ({bound})")
    weak = "" if verdict.walks_everywhere and verdict.limit_cycle else "WEAK: "
    return f"verdict: {weak}{''.join(parts)}"
