"""The four-state machine of each leg (Fig. 3), read from the contact set.

The paper identifies each leg's state from its constraint configuration, so
that disturbances cannot break the cycle (Section IV-A; model.md):
heel on the ground -> 1 (stance, from heel strike); toe on the ground and
heel off -> 2 (from heel off); foot off the ground, knee not at its stop -> 3
(swing, from toe off); foot off the ground, knee at its stop -> 4 (extended
swing leg). The knee stop is held locked (bilateral) while the leg is in
state 1 or 4 once the knee has reached it (the paper's "locking" knee).
"""
from __future__ import annotations

#: bits of the constraint mask (CONSTRAINTS order)
TOE = (0, 2)
HEEL = (1, 3)
KNEE = (4, 5)


def leg_state(mask: int, leg: int) -> int:
    """State 1-4 of leg 0 (right) or 1 (left) for a constraint bit mask."""
    if mask >> HEEL[leg] & 1:
        return 1
    if mask >> TOE[leg] & 1:
        return 2
    return 4 if mask >> KNEE[leg] & 1 else 3


def knee_locked(mask: int, leg: int) -> bool:
    """True where the leg's knee is at its stop and held there (states 1, 4)."""
    return bool(mask >> KNEE[leg] & 1) and leg_state(mask, leg) in (1, 4)
