"""The wall-time budget of a whole `walktune optimize` (--max-time): one deadline.

The budget covers every stage: reading the start gait, compiling the NLP's
flows (`_compiled`), the initial guess, IPOPT and the verification by
simulation. Each stage asks `Deadline.remaining()` before it starts (the
compile is refused at once when its measured time does not fit,
`compile_time`), IPOPT gets what is left after a reserve for the
verification, and the compiler process is killed at the deadline.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

from walktune.errors import ConfigError, WalktuneError

__all__ = ["BudgetTooShort", "Deadline", "TimeBudgetExceeded", "ipopt_time"]


class TimeBudgetExceeded(WalktuneError):
    """--max-time ran out before the command could finish (exit status 1: the
    input was fine, the run did not finish in time; nothing is written)."""


class BudgetTooShort(TimeBudgetExceeded, ConfigError):
    """The budget cannot hold a stage that must run first (the compile,
    by its measured time): refused before that stage starts (exit status 2)."""


@dataclass(frozen=True)
class Deadline:
    """max_time: the budget, s (None: no budget); end: its time.monotonic();
    label: how the budget is named in messages (the option that set it)."""

    max_time: float | None = None
    end: float = math.inf
    label: str = "--max-time"

    @classmethod
    def after(cls, max_time: float | None, label: str = "--max-time") -> Deadline:
        """A deadline `max_time` s from now (None: never)."""
        if max_time is None:
            return cls(label=label)
        return cls(float(max_time), time.monotonic() + float(max_time), label)

    def remaining(self) -> float:
        """Seconds left (inf without a budget; <= 0 once it passed)."""
        return math.inf if self.max_time is None else self.end - time.monotonic()

    @property
    def expired(self) -> bool:
        return self.remaining() <= 0

    def check(self, stage: str) -> None:
        """Raise TimeBudgetExceeded when the budget ran out, naming the stage that could not start."""
        if self.expired:
            raise TimeBudgetExceeded(f"{self.label} {self.max_time:g} s ran out before {stage}; nothing written")


def ipopt_time(deadline: Deadline, *, reserve: float, after: str) -> float | None:
    """IPOPT's wall time, s: what `deadline` leaves after `reserve` s (the verification's, kept for it); None
    without a budget. TimeBudgetExceeded (one line: the budget, what ran before (`after`), the reserve) when
    nothing is left."""
    if deadline.max_time is None:
        return None
    left = deadline.remaining() - reserve
    if left <= 0:
        raise TimeBudgetExceeded(f"{deadline.label} {deadline.max_time:g} s: too little left for IPOPT after the"
                                 f" {after} (the verification needs about {reserve:.0f} s); nothing written")
    return left
