"""Rebounds below the event location's resolution, held by the limit of their impacts.

The plastic impact of eq. (5) at an arrival may release a constraint it held
(a held point, a knee at its stop): the arrival's impulse lifts it off its
surface with a small separating velocity v > 0. When the mode after the
impact pulls it back with a gap acceleration a < 0 (eq. (7)), its free
flight rises v^2 / (2 |a|) above where it starts and lasts 2 v / |a|. If
its top stays within the event threshold `THR_GAP` of the surface
(`rebounds`: REBOUND_HEIGHT), the flight lies inside the event location's
resolution: the guard fires only once the constraint is THR_GAP past its
surface, so the re-strike arrives with the speed sqrt(v^2 + 2 |a| (gap +
THR_GAP)) of the fall through the threshold, not with v (the arriving
points are moved back onto the ground before their impact,
`walktune.sim.surface`, but keep that speed). Where that re-strike's
plastic impact releases the other constraint as such a rebound in turn,
the two strike in turn microseconds apart, each impact driven by the
threshold's fall rather than by the flight, until the chattering budget
ends the run (docs/robot.md, "Convergence with the defaults": a left toe
and the left knee's stop arriving together at zero gap, the toe released
at 6.8e-4 m/s under -2860 m/s^2, a top of 8e-11 m, striking again at
2.5e-3 m/s and releasing the knee at 6e-4 rad/s under -884 rad/s^2, a top
of 2e-10 rad).

Each plastic impact is a projection of the velocity in the kinetic metric M
(eq. (5), Moreau's decomposition); impacts in turn on two constraints, with
flights between them that the mode's finite forces turn round, end with both
held at zero rate, the velocity their projection onto the rows held together
(von Neumann's alternating projections) up to what those forces do over the
flights (of total duration O(v / |a|), under a microsecond here: the same
order as what the threshold itself gives away). `hold_rebounds` takes that
outcome at once: eq. (5) again at the post-impact state, with the impact's
held set and the rebounding rows as equalities (their separating velocity
taken out; the impulse that takes it, of either sign, stands for the mode's
forces over the flight, so no sign test applies to it). The simulator
(`walktune.sim.events`) takes it only at the re-strike of a rebound that
releases another rebound (a single rebound's re-strike is an ordinary
impact, located like every other), and only where a consistent mode holds
them; elsewhere the event is as before. Frictionless impacts only: with a
finite friction coefficient (the sliding impacts of
`walktune.contact.impact_friction`) the events are as before. The exact
stride Jacobian's replay of a traced rollout (`walktune.stability.sensitivity.stride`)
differentiates one impact per event: at an event whose rebounds were held
it raises its error for an impact whose rows it cannot differentiate (none
of the rollouts of bench/identity.py, nor Table II, tuned_efficient,
optimized_joints or the speed library (configs/gains/speeds) from fig4,
fig5 and fig6 under RK4 steps of 2 ms, has such an event).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from walktune.contact.impact import impact
from walktune.model.symbolic import CONSTRAINTS
from walktune.sim.guards import THR_GAP

if TYPE_CHECKING:
    from walktune.model.biped import Biped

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


def hold_rebounds(biped: Biped, x: np.ndarray, *, held: int, hold: int, locked: Sequence[str], slope: float,
                  model: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """The state (18,) after eq. (5) at x (a post-impact state, the configuration unchanged) with the
    impact's held set `held` (bit mask: the constraints held before it and the arrivals) and the rows of
    `hold` (bit mask, a subset: the rebounds) as equalities (`walktune.contact.impact`'s bilateral rows);
    locked: the knees locked in the mode before the impact; biped: `walktune.Biped`; model: (M, A) at x's
    configuration (the simulator's kernels)."""
    names = [CONSTRAINTS[i] for i in range(6) if (held | hold) >> i & 1]
    both = [CONSTRAINTS[i] for i in range(6) if hold >> i & 1 and CONSTRAINTS[i] not in locked]
    v = impact(biped, x[:9], x[9:], names, slope, locked=locked, model=model, bilateral=both)
    return np.concatenate((x[:9], v))
