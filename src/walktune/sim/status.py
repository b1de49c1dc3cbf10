"""The status words of a rollout, and the one place a status is decided
(the actuation words: `walktune.plant.variant.Actuation`)."""
from __future__ import annotations

from collections.abc import Sequence
from enum import StrEnum

__all__ = ["STALL_SPEED", "STALL_WINDOW", "Ended", "Status", "decide_status"]


class Status(StrEnum):
    """How a rollout (or a trial's scenario) ended.

    walking: walked the whole duration; stalled: stopped walking (stands
    still or creeps), no fall; fell: the torso centre of mass got too low,
    or a point other than the feet touched the ground; diverged: NaN or
    unbounded state; chattering: too many events in too short a time
    (Zeno-like); budget: the step or wall-time budget ran out; error: an
    unexpected exception (never a scored trial).
    """

    WALKING = "walking"
    STALLED = "stalled"
    FELL = "fell"
    DIVERGED = "diverged"
    CHATTERING = "chattering"
    BUDGET = "budget"
    ERROR = "error"


class Ended(Exception):
    """Ends a rollout early with a status and reason (`decide_status`'s `ended`)."""

    def __init__(self, status: Status, reason: str):
        super().__init__(reason)
        self.status, self.reason = status, reason


#: m/s: a rollout slower than this over the window has stalled
STALL_SPEED = 0.05
#: s: a rollout with no foot strike in this last part of the window has stalled
STALL_WINDOW = 2.0


def decide_status(ended: tuple[str, str] | None, *, measured: bool, strike_times: Sequence[float], window_end: float,
                  speed: float) -> tuple[Status, str]:
    """The status and reason of a rollout.

    ended: (status, reason) of a rollout the simulator ended early (a fall,
    divergence, chattering, a budget), or None when it reached its duration;
    measured: the metrics window could be measured (a few samples in it);
    strike_times: s, the foot strikes; window_end: s, the end of the metrics
    window; speed: m/s over the window. A rollout that reached its duration
    (and was measured) has stalled when no foot struck in its last `STALL_WINDOW` s or its
    speed is under `STALL_SPEED`; it walked otherwise.
    """
    if ended is not None:
        return Status(ended[0]), ended[1]
    if not measured:
        return Status.WALKING, ""
    late = [t for t in strike_times if t >= window_end - STALL_WINDOW]
    if not late or speed < STALL_SPEED:
        return Status.STALLED, "stopped walking"
    return Status.WALKING, ""
