"""A contact mode and its flags: the numbers through which the plant sees it.

A mode is the set of held constraints (bit mask, CONSTRAINTS order), the
subset of them held with zero force by the controller (`joints` only:
sliding) and the forward legs (bit 0 right, bit 1 left; Fig. 3's state 4).
`Mode.flags` writes it as the plant's parameter entries act, slide, mon,
fwd (`walktune.plant.layout.P`): the one encoder for the simulator, the
code generator and the optimiser. With Coulomb friction a mode also says
which feet slip, and which way (`slip`; `Mode.slip_signs` writes the P
entry "slip" of the friction variants, `walktune.plant.friction`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walktune.controller.leg_state import KNEE, knee_locked, leg_state
from walktune.plant.layout import P

__all__ = ["FLAGS", "N_FLAGS", "Mode", "monitored"]

#: where the mode's flags act, slide, mon, fwd live in p (contiguous)
FLAGS = slice(P.slice("act").start, P.slice("fwd").stop)
#: act (6), slide (6), mon (6), fwd (2)
N_FLAGS = FLAGS.stop - FLAGS.start
assert [P.slice(n) for n in ("act", "slide", "mon", "fwd")] == [
    slice(FLAGS.start + o, FLAGS.start + o + k) for o, k in ((0, 6), (6, 6), (12, 6), (18, 2))]


@dataclass(frozen=True)
class Mode:
    """act: held constraints (bit mask); slide: those held with zero force by
    the controller (bit mask, subset of act; `joints` only); fwd: the
    forward legs (bit mask, bit 0 right, bit 1 left); slip: per foot
    (right, left) 0 sticking, +1 / -1 slipping forward / backward along the
    ground tangent (friction variants only; a foot off the ground: 0)."""

    act: int
    slide: int = 0
    fwd: int = 0b11
    slip: tuple[int, int] = (0, 0)

    def leg_states(self) -> tuple[int, int]:
        return leg_state(self.act, 0, self.fwd), leg_state(self.act, 1, self.fwd)

    def monitored(self) -> np.ndarray:
        """1 for held constraints whose force is watched (all but locked knees)
        (6,); a copy of the mode's cached flags."""
        return monitored(self.act, self.fwd).copy()

    def flags(self) -> np.ndarray:
        """The P entries act, slide, mon, fwd (N_FLAGS,) of the mode, 0/1
        floats (cached per mode; read-only)."""
        v = _FLAG_CACHE.get(self)
        if v is None:
            v = np.concatenate(([self.act >> i & 1 for i in range(6)], [self.slide >> i & 1 for i in range(6)],
                                monitored(self.act, self.fwd), [self.fwd & 1, self.fwd >> 1 & 1])).astype(float)
            v.flags.writeable = False
            _FLAG_CACHE[self] = v
        return v


    def slip_signs(self) -> np.ndarray:
        """The P entry "slip" (2,) of the mode: the feet's slip signs as floats (read-only)."""
        v = np.array(self.slip, float)
        v.flags.writeable = False
        return v

    def with_slip(self, slip: tuple[int, int]) -> Mode:
        """The same mode with the feet's slip signs `slip`."""
        return Mode(self.act, self.slide, self.fwd, (int(slip[0]), int(slip[1])))


_MON: dict[tuple[int, int], np.ndarray] = {}
_FLAG_CACHE: dict[Mode, np.ndarray] = {}


def monitored(act: int, fwd: int) -> np.ndarray:
    """`Mode.monitored` (cached per act and fwd; read-only)."""
    mon = _MON.get((act, fwd))
    if mon is None:
        mon = np.ones(6)
        for leg in (0, 1):
            if knee_locked(act, leg, fwd):
                mon[KNEE[leg]] = 0.0
        mon.flags.writeable = False
        _MON[(act, fwd)] = mon
    return mon
