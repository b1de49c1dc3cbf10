"""A stand-in for `walktune optimize` in the library's refine stage: a TESTING HOOK only.

`ScriptedRefiner` has the signature of
`walktune.library.refine.optimize_refiner` and returns gain values that a
test chose (a function of the entry's gains), without IPOPT: so the
stage's accept / reject logic can be tested on the fake rollout
(`walktune.testing.fake`) in milliseconds. It records every call.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from walktune.library.refine import RefinerResult

__all__ = ["ScriptedRefiner"]


class ScriptedRefiner:
    """values(gains) -> {flat name: value} or None (the optimiser verified
    nothing); calls: the keyword arguments of each call."""

    def __init__(self, values: Callable[[Any], Mapping[str, float] | None], summary: str = "scripted refiner"):
        self.values = values
        self.summary = summary
        self.calls: list[dict[str, Any]] = []

    def __call__(self, *, gains: Any, space_file: str, speed: float, speed_tol: float, actuation: str, initial: str,
                 verify_initials: Any, settings: Any) -> RefinerResult:
        self.calls.append({"gains": gains, "space_file": space_file, "speed": speed, "speed_tol": speed_tol,
                           "actuation": actuation, "initial": initial, "verify_initials": list(verify_initials),
                           "settings": settings})
        values = self.values(gains)
        values = None if values is None else {k: float(v) for k, v in values.items()}
        return RefinerResult(values, self.summary if values is not None else f"{self.summary}: nothing verified",
                             {"scripted": True})
