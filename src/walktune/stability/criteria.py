"""When a gait counts as periodic, stable, recovered (the definitions of the report and the push margins).

The state at successive right heel strikes is the Poincare section of the
gait: on a limit cycle it repeats. `stride_spread` measures how far it is
from repeating, the same quantity as the simulator's `stride_spread` metric
(mean norm of the change of [y, th, th1..th6, qdot] (17,) from one right
heel landing to the next, a bouncing heel's re-strike left out, m, rad, m/s, rad/s mixed) but over any window.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from walktune.sim.landings import landings

__all__ = [
    "PERIODIC_SPREAD",
    "right_heel_strikes",
    "stride_spread",
    "Recovery",
    "recovery",
    "is_stable",
]

#: A gait is periodic when its stride spread is at most this (the unit mix of
#: `stride_spread`). The paper's unpushed gaits in `ideal` sit two orders of
#: magnitude below it (about 1e-3); a gait still converging after a push, or
#: one that never settles, sits above it.
PERIODIC_SPREAD = 0.05
#: ... or at most this many times the unpushed run's spread over the same window.
REFERENCE_FACTOR = 3.0


def right_heel_strikes(strikes: Sequence, t_from: float = -math.inf, t_to: float = math.inf) -> list:
    """The right heel's landings (`walktune.sim.landings`: strike events, a
    bouncing heel's re-strike left out, the rule applied over the whole list),
    t in [t_from, t_to]."""
    return [e for e in landings(strikes, "r") if t_from - 1e-9 <= e.t <= t_to + 1e-9]


def stride_spread(strikes: Sequence, t_from: float = -math.inf, t_to: float = math.inf) -> float:
    """Mean norm of the change of the post-impact state (y, angles, qdot:
    17 numbers) between successive right heel strikes in [t_from, t_to];
    NaN with fewer than 3 such strikes."""
    sel = right_heel_strikes(strikes, t_from, t_to)
    if len(sel) < 3:
        return math.nan
    S = np.array([np.r_[e.q[1:], e.qdot] for e in sel])
    return float(np.mean(np.linalg.norm(np.diff(S, axis=0), axis=1)))


@dataclass(frozen=True)
class Recovery:
    """The verdict on one pushed run against its unpushed reference.

    recovered: no fall and periodic again in the last window; spread,
    reference_spread: `stride_spread` of the pushed and the unpushed run
    over [t_from, t_to] (s); threshold: the spread allowed; reason: why not
    recovered ('' when recovered)."""

    recovered: bool
    spread: float
    reference_spread: float
    threshold: float
    t_from: float
    t_to: float
    reason: str = ""


def recovery(pushed, reference, t_from: float, t_to: float) -> Recovery:
    """Recovered: the pushed run (a `RolloutSummary`) did not fall or stall,
    and its stride spread over [t_from, t_to] is at most
    max(PERIODIC_SPREAD, REFERENCE_FACTOR x the unpushed reference's spread
    over the same window). It may settle on another cycle than before the
    push (the paper's slow gait did)."""
    ref = stride_spread(reference.strikes, t_from, t_to) if reference is not None else math.nan
    threshold = PERIODIC_SPREAD if not math.isfinite(ref) else max(PERIODIC_SPREAD, REFERENCE_FACTOR * ref)
    spread = stride_spread(pushed.strikes, t_from, t_to)
    if pushed.status != "walking":
        reason = f"{pushed.status}: {pushed.reason}" if pushed.reason else pushed.status
        return Recovery(False, spread, ref, threshold, t_from, t_to, reason)
    if not math.isfinite(spread):
        return Recovery(False, spread, ref, threshold, t_from, t_to,
                        f"fewer than 3 right heel strikes in [{t_from:g}, {t_to:g}] s")
    if spread > threshold:
        return Recovery(False, spread, ref, threshold, t_from, t_to,
                        f"not periodic by the end: stride spread {spread:.3g} > {threshold:.3g}")
    return Recovery(True, spread, ref, threshold, t_from, t_to)


def is_stable(summary, t_from: float, t_to: float) -> bool:
    """Walked the whole run and periodic over [t_from, t_to] (stride spread
    at most PERIODIC_SPREAD)."""
    spread = stride_spread(summary.strikes, t_from, t_to)
    return summary.status == "walking" and math.isfinite(spread) and spread <= PERIODIC_SPREAD
