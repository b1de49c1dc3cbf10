"""The four-state machine of each leg (Fig. 3), read from the contact set.

The paper identifies each leg's state from its constraint configuration, so
that disturbances cannot break the cycle (Section IV-A; model.md):
heel on the ground -> 1 (stance, from heel strike); toe on the ground and
heel off -> 2 (from heel off); foot off the ground -> 3 (swing, from toe
off), except 4 when the knee is at its stop on a forward swing leg (the
paper: "state 4 - toe and heel off ground and extended knee on a forward
swing leg"). A leg is forward when its ankle is ahead of the hip along the
ground. (model.md leaves "forward" out; without it, a leg that leaves the
ground behind the body with a straight knee, as in the paper's fig6 start,
would be in state 4, where Table II has no hip spring, and never swing.)
The knee stop is held locked (bilateral) while the leg is in state 1 or 4
once the knee has reached it (the paper's "locking" knee).

`fwd` is a bit mask of the forward legs (bit 0 right, bit 1 left).
"""
from __future__ import annotations

#: bits of the constraint mask (CONSTRAINTS order)
TOE = (0, 2)
HEEL = (1, 3)
KNEE = (4, 5)


def leg_state(mask: int, leg: int, fwd: int = 0b11) -> int:
    """State 1-4 of leg 0 (right) or 1 (left) for a constraint bit mask."""
    if mask >> HEEL[leg] & 1:
        return 1
    if mask >> TOE[leg] & 1:
        return 2
    return 4 if mask >> KNEE[leg] & 1 and fwd >> leg & 1 else 3


def knee_locked(mask: int, leg: int, fwd: int = 0b11) -> bool:
    """True where the leg's knee is at its stop and held there (states 1, 4)."""
    return bool(mask >> KNEE[leg] & 1) and leg_state(mask, leg, fwd) in (1, 4)
