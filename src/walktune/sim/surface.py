"""Arriving foot points onto the ground at their impact.

An arrival is located just before its gap crosses the -1e-9 m event
threshold (the driver's Illinois `locate`; `walktune.sim.guards.locate` is
its Python reference), so its point strikes 1e-9 m inside the ground; a
point released a moment before with drift (eq. (3)'s held rows are kept at
the acceleration level, with Baumgarte's drift terms, so a held point sits
a few nm off its surface) is armed relative to where it starts and strikes
a few nm further in.
`onto_surface` moves the configuration so that such points are on the
ground before the plastic impact of eq. (5): the least change of q in the
mass metric (M) that zeroes their gaps to first order and leaves every held
constraint's rows (normal, no-slip, knee stop) unchanged:

    dq = M^-1 C^T (C M^-1 C^T)^-1 r,   r = (-gap of each such point, 0 for each held row),

the gaps' rows being their exact gradients (eq. (3)'s normal rows), so the
gaps left are of second order in dq (dq is a few nm: 1e-17 m). The
velocities are not changed (the impact then acts on them). Only points at
most `depth` below the ground are moved: those the event location left
there (1e-9 m, the event threshold; a few nm after a released contact's
drift); a point found deeper (an event not located, at the first fixed
step of a mode) strikes where it is, as before.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np

from walktune.contact.constraints import active_rows
from walktune.model.symbolic import CONSTRAINTS

if TYPE_CHECKING:
    from walktune.ground import Terrain
    from walktune.sim.result import RolloutResult

__all__ = ["held_rows", "onto_surface", "touchdown_gaps"]


class _Points(Protocol):
    def points(self, q: np.ndarray) -> Mapping[str, np.ndarray]: ...


def onto_surface(q: np.ndarray, gaps: np.ndarray, M: np.ndarray, A: np.ndarray, *, held: int,
                 arrivals: Sequence[int], depth: float) -> tuple[np.ndarray, np.ndarray] | None:
    """(q+ (9,), dq+/dq (9, 9)): the configuration with the arriving foot
    points below the ground moved onto it, and its derivative to first
    order, I - M^-1 C^T (C M^-1 C^T)^-1 [A_below; 0] (the change of M and
    of the rows with q, of the order of the gaps: dropped; the exact stride
    Jacobian's reset takes the whole derivative,
    `walktune.stability.sensitivity.plant`'s projection: the dropped term
    is 3e-8 of dq+/dq, and a slow re-strike divides it by its tiny gap
    rate); None when none is below.

    q: (9,) configuration; gaps: (6,) the constraints' gaps (m; CONSTRAINTS
    order) at q; M (9, 9), A (10, 9, ROWS order): eq. (3)'s mass matrix and
    rows at q; held: bit mask (CONSTRAINTS order) of the held constraints,
    whose rows stay unchanged; arrivals: CONSTRAINTS indices arriving;
    depth: m, the deepest gap moved (a point deeper is left where it is)."""
    below = [i for i in arrivals if i < 4 and -depth <= gaps[i] < 0.0]
    if not below:
        return None
    rows = below + held_rows(held)  # normal rows of the points below (ROWS: n_toe_r ... n_heel_l first), then held rows
    nb = len(below)
    C = A[rows]
    MiCt = np.linalg.solve(M, C.T)
    S = C @ MiCt
    rhs = np.zeros((len(rows), nb + 1))
    rhs[:nb, 0] = -np.asarray(gaps, float)[below]
    rhs[:nb, 1:] = np.eye(nb)
    try:
        sol = np.linalg.solve(S, rhs)
    except np.linalg.LinAlgError:  # dependent rows (a degenerate pose): the least-squares multipliers
        sol = np.linalg.lstsq(S, rhs, rcond=None)[0]
    return np.asarray(q, float) + MiCt @ sol[:, 0], np.eye(9) - MiCt @ sol[:, 1:] @ A[below]


def held_rows(held: int) -> list[int]:
    """The rows (ROWS indices) that `onto_surface` leaves unchanged for the held constraints (bit mask,
    CONSTRAINTS order): their normal and knee rows, then their no-slip rows, without a heel's no-slip row
    when its foot is held at both points (it follows from the other three)."""
    names = [CONSTRAINTS[i] for i in range(6) if held >> i & 1]
    uni, slip = active_rows(names)
    for foot in (0, 1):
        if (held >> (2 * foot)) & 3 == 3:
            slip.remove(5 + 2 * foot)
    return uni + slip


def touchdown_gaps(*, biped: _Points, result: RolloutResult, terrain: Terrain) -> list[float]:
    """|gap| (m) of every arriving foot point to the terrain at the rollout's
    touch-down events ('strike' and 'touchdown'), in event order: the
    distance (y - h(x)) / sqrt(1 + h'^2) of `walktune.ground.Terrain.gap`
    (numpy, independent of the kernels) of each foot point the event names
    (knee stops are not points on the ground) at the event's recorded
    configuration (after the impact, so after `onto_surface`).

    biped: the model whose `points(q)` gives the named points' (x, y) (m);
    result: the rollout; terrain: the ground it ran on."""
    out: list[float] = []
    for e in result.events:
        if e.kind in ("strike", "touchdown"):
            P = biped.points(e.q)
            out += [abs(float(terrain.gap(*P[n]))) for n in e.detail.split(",") if n in P and "knee" not in n]
    return out
