"""An experiment's verdict against the paper's claim."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Verdict"]


@dataclass(frozen=True)
class Verdict:
    """An experiment's verdict in one mode against the paper's claim.

    passed: the claim holds (None when it cannot be judged, e.g. the gait
    does not walk with the exact model); text: the verdict as the report
    prints it ('matches (+3 %)', 'differs: 4 of 6', ...)."""

    passed: bool | None
    text: str

    def __str__(self) -> str:
        return self.text
