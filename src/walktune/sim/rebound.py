"""Rebounds below the event location's resolution, held by the Zeno limit of their impacts.

The plastic impact of eq. (5) at an arrival may release a constraint it held
(a held point, a knee at its stop): the arrival's impulse lifts it off its
surface with a small separating velocity v > 0. When the mode after the
impact pulls it back with a gap acceleration a < 0 (eq. (7)), its free
flight rises only v^2 / (2 |a|) above where it starts and lasts 2 v / |a|.
If that top stays within the event threshold `THR_GAP` of its surface, the
flight lies inside the event location's resolution: the guard fires only
once the constraint is 1e-9 m (rad) past its surface, so the re-strike
arrives with the speed sqrt(v^2 + 2 |a| (THR_GAP + gap)) of the fall
through the threshold, not with v, and its plastic impact can release the
other constraint in turn, at a speed again set by the threshold: the two
strike in turn microseconds apart until the chattering budget ends the run
(docs/robot.md, "Convergence with the defaults": a toe and a knee stop
arriving together at zero gap).

In exact arithmetic those impacts are Zeno's: each plastic impact is a
projection of the velocity in the kinetic metric M (eq. (5), Moreau), the
flights between them shrink, and the velocities tend to the projection onto
the rows of both constraints held together (von Neumann's alternating
projections); the mode's finite forces act over flights of total duration
O(v / |a|) (under a microsecond here), the same order as what the threshold
itself gives away. `rebounds` finds the constraints an impact released
this way, and `hold_rebounds` takes that limit at once: eq. (5) again at the
post-impact state, the impact's held set with the rebounding rows as
equalities (their separating velocity taken out; the momentum an impulse of
either sign takes from them is what the mode's forces take over the flight,
so no sign test applies to it). The simulator keeps that outcome only where
a consistent mode holds it (`walktune.sim.events`); elsewhere the event is
as before.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from walktune.contact.impact import impact
from walktune.model.symbolic import CONSTRAINTS
from walktune.sim.guards import THR_GAP

__all__ = ["REBOUND_HEIGHT", "hold_rebounds", "rebounds"]

#: m (rad): a released constraint whose free flight would not rise more than this above its surface rebounds
#: below the event location's resolution (the event threshold `walktune.sim.guards.THR_GAP`)
REBOUND_HEIGHT = THR_GAP


def rebounds(gap: np.ndarray, gap_rate: np.ndarray, gdd: np.ndarray, *, among: int, depth: float) -> int:
    """Bit mask (CONSTRAINTS order) of the constraints among `among` (bit mask: those the impact held or
    that arrived, free in the mode selected after it) that rebound below the event location's resolution
    (module docstring): at most `depth` (m, rad) below their surface and not above it by more than
    REBOUND_HEIGHT, separating (gap_rate > 0) and pulled back (gdd < 0) so that their flight's top,
    gap + gap_rate^2 / (2 |gdd|), stays within REBOUND_HEIGHT of the surface.

    gap, gap_rate (6,): m or rad, m/s or rad/s, after the impact; gdd (6,): m/s^2 or rad/s^2, the gap
    accelerations in the selected mode (eq. (7), aux entry "gdd")."""
    g, r, a = (np.asarray(v, float).tolist() for v in (gap, gap_rate, gdd))
    out = 0
    for i in range(6):
        if among >> i & 1 and -depth <= g[i] <= REBOUND_HEIGHT and r[i] > 0.0 and a[i] < 0.0 \
                and g[i] + r[i] * r[i] / (-2.0 * a[i]) <= REBOUND_HEIGHT:
            out |= 1 << i
    return out


def hold_rebounds(x: np.ndarray, *, held: int, hold: int, locked: Sequence[str], slope: float,
                  model: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The state (18,) after eq. (5) at x (a post-impact state, the configuration unchanged) with the
    impact's held set `held` (bit mask: the constraints held before it and the arrivals) and the rows of
    `hold` (bit mask, a subset: the rebounds) as equalities (`walktune.contact.impact`'s bilateral rows);
    locked: the knees locked in the mode before the impact; model: (M, A) at x's configuration."""
    names = [CONSTRAINTS[i] for i in range(6) if (held | hold) >> i & 1]
    both = [CONSTRAINTS[i] for i in range(6) if hold >> i & 1 and CONSTRAINTS[i] not in locked]
    v = impact(None, x[:9], x[9:], names, slope, locked=locked, model=model,  # type: ignore[arg-type]
               bilateral=both)
    return np.concatenate((x[:9], v))
