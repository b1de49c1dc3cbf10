"""Landings: the strike events that begin a step (`landings`, `foot_of`).

A foot's *landing* is its first strike after the other foot's: the swing
leg reaching the ground. A heel that bounces off and strikes again within
the same step (a re-strike, e.g. about 15 ms after the landing) gives a
second 'strike' event of the same foot before the other foot lands; that
re-strike is not a landing. The stride of a leg runs from one landing of it
to the next; its Poincare section (`walktune.stability.return_map`), its
period and the `stride_spread` metric use landings.

In a gait whose strikes alternate between the feet (every strike a landing:
no re-strike) the landings are all the strikes, so a rule over landings
gives the same numbers as the same rule over all strikes.
"""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

__all__ = ["foot_of", "landings"]


def foot_of(event: Any) -> str | None:
    """'r' or 'l': the foot whose points (toe_<side>, heel_<side>) land in the
    strike event `event` (its `detail`, comma-separated names); None if none does."""
    for name in event.detail.split(","):
        if name.startswith(("heel_", "toe_")) and name[-2:] in ("_r", "_l"):
            return name[-1]
    return None


def landings(events: Iterable[Any], side: str | None = None, *, start: str | None = None) -> list:
    """The strike events (kind 'strike') that are landings (module docstring),
    in order; with `side` ('r' or 'l') only those in which heel_<side> lands.

    start: the foot that landed last before the first event ('r', 'l'; None:
    unknown, the first strike is a landing): a rollout that starts right after
    a right heel strike passes 'r', so that the bounce of that strike is not
    taken for the next landing."""
    if side not in (None, "r", "l") or start not in (None, "r", "l"):
        raise ValueError(f"side = {side!r}, start = {start!r}: expected 'r', 'l' or None")
    out = []
    last = start
    for e in events:
        if e.kind != "strike":
            continue
        foot = foot_of(e)
        if foot is None:
            continue
        if foot != last and (side is None or f"heel_{side}" in e.detail.split(",")):
            out.append(e)
        last = foot
    return out
