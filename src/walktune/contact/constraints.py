"""Which rows of eq. (3) a set of active constraints brings."""
from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from walktune.model.symbolic import CONSTRAINTS

_NORMAL = {"toe_r": 0, "heel_r": 1, "toe_l": 2, "heel_l": 3}
_TANGENT = {"toe_r": 4, "heel_r": 5, "toe_l": 6, "heel_l": 7}
_KNEE = {"knee_r": 8, "knee_l": 9}


def parse_active(active: Iterable[str] | int) -> tuple[str, ...]:
    """Validate constraint names (or a bit mask in CONSTRAINTS order)."""
    if isinstance(active, (int, np.integer)):
        return tuple(c for i, c in enumerate(CONSTRAINTS) if int(active) >> i & 1)
    names = tuple(active)
    for a in names:
        if a not in CONSTRAINTS:
            raise ValueError(f"unknown constraint {a!r} (known: {', '.join(CONSTRAINTS)})")
    return names


def active_rows(active: Iterable[str] | int) -> tuple[list[int], list[int]]:
    """(unilateral rows, no-slip rows) of eq. (3) for the active constraints.

    Unilateral: the normal row of each named point and the stop row of each
    named knee; no-slip: the tangential row of each named point (ROWS order).
    """
    names = parse_active(active)
    uni = [_NORMAL[a] for a in names if a in _NORMAL] + [_KNEE[a] for a in names if a in _KNEE]
    slip = [_TANGENT[a] for a in names if a in _TANGENT]
    return sorted(uni), sorted(slip)


def mask(active: Iterable[str] | int) -> int:
    """Bit mask (CONSTRAINTS order) of the active constraints."""
    return sum(1 << CONSTRAINTS.index(a) for a in parse_active(active))
