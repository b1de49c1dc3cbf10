"""Ruling out trial modes of the mode selection before their evaluation.

`walktune.sim.reset.select_mode` takes the first consistent mode of a fixed
order (`walktune.sim.modes.candidate_modes`, each contact mode with the
feet's slip signs of `walktune.sim.friction.slip_options`). A trial mode
that provably has a positive violation can never be that first one, so it
need not be evaluated: a `ReleaseScreen` holds what the selection's earlier
evaluations at the same state tell about the later ones.

The test is the release force of the 'qp' resolution (`Sliding.QP`,
`walktune.plant.torques.actuate`): a sliding constraint j of a mode (act,
slide, slip) needs its release force alpha_j >= 0 (`walktune.sim.modes.violation`:
the force eq. (7) needs to hold j under the eq. (15) torques of the leg
states without j). That force is lam0_j + (L u_j)_j with lam0 and L of
eq. (7) in the mode's held rows and slip signs and u_j the eq. (15) torques
of act without j: it depends on the state, act, the slip signs and j, never on
which other constraints slide. So once one evaluated trial (act, S, slip)
with j in S shows alpha_j < 0, every later trial (act, S', slip) with j in
S' is inconsistent. The 'qp' kernel gives the same doubles in every sliding
set (the same operations on the same inputs); the one-sliding 'qp1' kernel
computes them in another order (within 3e-9 N of the 'qp' kernel's on the
events of `bench/terrain.py --friction 0.8 --corr 0.2 --seed 2`), so a
release force rules out a trial only below -`RELEASE_MARGIN`.

A whole contact mode's group (its own evaluation, which gives the feet's
slip options, and those options) is skipped when every slip option it can
have is ruled out: a foot on the ground has one option (the sign of its
velocity along the ground, `slip_options`) where an earlier evaluation of
the same held set shows it moving by more than `SLIP_VEL_TOL` +
`VT_MARGIN`, else the three (0, +1, -1).

Only the early return of the first consistent mode can use the screen:
where no mode is consistent, the selection takes the least-violating one,
which needs every trial's violation (`select_mode` then evaluates the ones
the screen ruled out).
"""
from __future__ import annotations

from itertools import product

import numpy as np

from walktune.plant.layout import AUX
from walktune.plant.mode import Mode
from walktune.sim.friction import SLIP_VEL_TOL

__all__ = ["RELEASE_MARGIN", "VT_MARGIN", "ReleaseScreen"]

#: N: a release force below -RELEASE_MARGIN rules out the trials that slide its constraint (the 'qp1' and
#: 'qp' kernels' release forces of one constraint agree within 3e-9 N on the benchmark's events)
RELEASE_MARGIN = 1e-3
#: m/s: a foot's velocity along the ground from another trial of the same held set (the same within 4e-16 m/s on
#: the benchmark's events) tells which slip options the group has only when it is this far from `SLIP_VEL_TOL`
VT_MARGIN = 1e-9

_ALPHA, _VT = AUX.slice("alpha"), AUX.slice("v_t")
_ON_GROUND = (0b0011, 0b1100)
#: the constraints (indices) of each bit mask of the six
_BITS = tuple(tuple(j for j in range(6) if mask >> j & 1) for mask in range(64))


class ReleaseScreen:
    """What the evaluated trial modes of one selection (one state x, one fwd) show about the later ones: the
    release forces of their sliding constraints per (held set, slip signs, constraint) and the feet's
    velocities along the ground per held set (module docstring). Counts the trials it ruled out."""

    __slots__ = ("_alpha", "_vt", "ruled_out", "groups_skipped")

    def __init__(self) -> None:
        self._alpha: dict[tuple[int, tuple[int, int], int], float] = {}
        self._vt: dict[int, list[float]] = {}
        #: trial modes ruled out one by one, and contact modes whose whole group was skipped
        self.ruled_out = 0
        self.groups_skipped = 0

    def note(self, mode: Mode, aux: np.ndarray) -> None:
        """Record an evaluated trial mode's aux (NAUX,, finite)."""
        if mode.act not in self._vt:
            self._vt[mode.act] = aux[_VT].tolist()
        if mode.slide:
            alpha = aux[_ALPHA].tolist()
            for j in _BITS[mode.slide]:
                self._alpha.setdefault((mode.act, mode.slip, j), alpha[j])

    def _released(self, act: int, slide: int, slip: tuple[int, int]) -> bool:
        """A sliding constraint of (act, slide, slip) whose recorded release force is below -RELEASE_MARGIN."""
        get = self._alpha.get
        for j in _BITS[slide]:
            a = get((act, slip, j))
            if a is not None and a < -RELEASE_MARGIN:
                return True
        return False

    def rules_out(self, mode: Mode) -> bool:
        """Whether trial `mode` is inconsistent by the release forces recorded so far."""
        if mode.slide and self._released(mode.act, mode.slide, mode.slip):
            self.ruled_out += 1
            return True
        return False

    def rules_out_group(self, base: Mode, friction: bool) -> bool:
        """Whether every mode `select_mode` would try for contact mode `base` (itself, and with friction its
        feet's slip options) is inconsistent by the release forces recorded so far."""
        if not base.slide:
            return False
        if not friction:
            out = self._released(base.act, base.slide, base.slip)
        else:
            vt = self._vt.get(base.act)
            if vt is None:
                return False
            per_foot: list[tuple[int, ...]] = []
            for foot in (0, 1):
                v = vt[foot]
                if not base.act & _ON_GROUND[foot]:
                    per_foot.append((0,))
                elif abs(v) > SLIP_VEL_TOL + VT_MARGIN:
                    per_foot.append((1 if v >= 0 else -1,))
                elif abs(v) < SLIP_VEL_TOL - VT_MARGIN:
                    per_foot.append((0, 1, -1))
                else:
                    return False  # (too near the threshold to tell which options it has)
            out = all(self._released(base.act, base.slide, (s0, s1)) for s0, s1 in product(*per_foot))
        if out:
            self.groups_skipped += 1
        return out
