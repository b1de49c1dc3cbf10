"""One check of a library entry (pushes, model error, push margin, starts, MFPT): its name, verdict, summary and figures."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = ["CheckResult"]


@dataclass(frozen=True)
class CheckResult:
    """One check: name ('pushes' | 'model_error' | 'push_margin' | 'starts' |
    'mfpt'), passed, a one-line summary, figures (plain numbers:
    recovered/total, walked/run/draws, ...)."""

    name: str
    passed: bool
    summary: str
    figures: Mapping[str, Any] = field(default_factory=dict)
