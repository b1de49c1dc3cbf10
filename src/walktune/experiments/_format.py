"""Number and status formatting shared by the experiments' verdicts and the report."""
from __future__ import annotations

import math
from typing import Any

__all__ = ["fixed", "percent", "signed_percent", "status_text", "relative"]


def fixed(x: Any, digits: int = 2) -> str:
    """x with `digits` decimals, or 'n/a' when it is not a finite number."""
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "n/a"
    return f"{v:.{digits}f}" if math.isfinite(v) else "n/a"


def percent(x: float, digits: int = 1) -> str:
    """A fraction as '15.6 %' ('n/a' when not finite)."""
    return f"{100 * x:.{digits}f} %" if math.isfinite(x) else "n/a"


def signed_percent(x: float) -> str:
    """A relative difference as '+3 %' ('n/a' when not finite)."""
    return f"{100 * x:+.0f} %" if math.isfinite(x) else "n/a"


def status_text(summary) -> str:
    """'walks', 'stalls', 'fell at 4.59 s', ... of a RolloutSummary."""
    if summary.status == "walking":
        return "walks"
    if summary.status == "stalled":
        return "stalls"
    when = f" at {summary.t_end:.2f} s" if summary.status in ("fell", "diverged", "chattering") else ""
    return f"{summary.status}{when}"


def relative(ours: float, paper: float | None) -> float:
    """(ours - paper) / paper; NaN when either is missing or the paper's is 0."""
    if paper is None or not math.isfinite(ours) or paper == 0:
        return math.nan
    return (ours - paper) / paper

