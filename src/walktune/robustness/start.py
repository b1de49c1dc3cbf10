"""Where an episode starts: on the gait (a walking start), or at rest.

The mean first-passage time of the field (Byl & Tedrake 2009) is the
expected number of steps of the metastable gait before it falls: it is
measured from the gait, not from a start-up. A start from rest (an initial
state of configs/initial_states.yaml, all velocities zero) measures the
start-up as much as the walk, and on rough ground the start-up is where a
gait falls. So an episode starts, by default, from a **walking start**:

1. **settle**: the gait walks `SETTLE` s on flat ground from the initial
   state (its gains, actuation and robot profile; the exact controller model,
   sensor-noise seed 0, no push; feet that never slip, whatever friction the
   episodes walk with: a start from rest needs far more friction than the
   gait, docs/ground.md);
2. **pick**: the state in the middle of the last single-support phase of
   that walk whose stance foot is flat (its toe and heel on the ground, the
   other foot in the air, and at least `MIN_PHASE` s before and after the
   phase's ends): a trajectory sample of the settled gait, with the stance
   foot's two points as the contact points held (`WalkingStart`);
3. **place** (`place_on`): on flat ground the state as it is; on a rough
   terrain the state moved rigidly along x to the first x offset (>= 0) at
   which the stance foot's toe and heel are at the same terrain height, and
   along y so that they are on it (`walktune.simulate`'s rule,
   `walktune.sim.initial.settle_on_ground`), with the swing foot above the
   ground. The dynamics do not depend on where the biped stands, so the
   placed state is the settled gait's state exactly, with both stance points
   on the ground: the terrain draw starts after it, and its first
   disturbance is the next foot's landing.

The settle walk is the same for every episode of a run (it depends on the
gains, the initial state, the actuation and the robot profile only), so it
is computed once per process (`walking_start`, cached per set of pinned
kernels: the episodes pin theirs, `walktune.robustness.episodes.walk`). When the gait does
not walk `SETTLE` s on flat ground from rest, there is no gait to start
from: `walking_start` raises `NoGait` with what the rollout did, and the
episodes say so (their cause) instead of measuring the start-up.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

import walktune
from walktune.config import load_initial_states
from walktune.errors import SimulationError
from walktune.sim.result import Status

__all__ = ["MIN_PHASE", "SETTLE", "STARTS", "SWING_CLEARANCE", "NoGait", "WalkingStart", "pick_state", "place_on",
           "walking_start"]

#: s of flat-ground walking before the state is picked (about 20 steps of the library's gaits)
SETTLE = 20.0
#: s: the picked single-support phase lasts at least 2 x this; the state is at its middle
MIN_PHASE = 0.02
#: the starts of an episode: 'walking' (the default: on the settled gait) or 'rest' (the initial state)
STARTS = ("walking", "rest")
#: the foot points' bits in a rollout's `active` (walktune.sim: toe_r, heel_r, toe_l, heel_l)
_BITS = {"toe_r": 0, "heel_r": 1, "toe_l": 2, "heel_l": 3}
#: m: the swing foot's toe and heel are at least this far above the placed state's ground
SWING_CLEARANCE = 1e-3
#: m: the x offsets of `place_on` are searched on this grid, then refined (brentq)
_GRID = 2e-3
#: m: the farthest x offset `place_on` looks at
_REACH = 50.0


class NoGait(SimulationError):
    """The gait does not walk on flat ground from its initial state: there is no walking start."""


@dataclass(frozen=True)
class WalkingStart:
    """A state on the settled gait (module docstring).

    q, qdot: (9,) state (m, rad; m/s, rad/s) as in the settle walk, on flat
    ground; touching: the stance foot's contact points ('toe_l', 'heel_l');
    foot: 'r' or 'l', the stance foot (the foot of the last step, so the next
    step is the other foot's); t: s, its time in the settle walk; steps:
    strikes of the settle walk before it."""

    q: np.ndarray
    qdot: np.ndarray
    touching: tuple[str, str]
    foot: str
    t: float
    steps: int


def _phases(active: np.ndarray, t: np.ndarray) -> list[tuple[int, int, str]]:
    """(first, last sample index, stance foot) of every run of samples with one foot flat and the other in the air."""
    foot = np.full(active.shape, "", dtype=object)
    a = active.astype(int)
    r = (a >> _BITS["toe_r"] & 1) + (a >> _BITS["heel_r"] & 1)
    left = (a >> _BITS["toe_l"] & 1) + (a >> _BITS["heel_l"] & 1)
    foot[(r == 2) & (left == 0)] = "r"
    foot[(left == 2) & (r == 0)] = "l"
    out = []
    i = 0
    n = len(foot)
    while i < n:
        j = i
        while j + 1 < n and foot[j + 1] == foot[i]:
            j += 1
        if foot[i]:
            out.append((i, j, str(foot[i])))
        i = j + 1
    return out


def pick_state(res: Any) -> WalkingStart | None:
    """The state in the middle of the last flat-footed single-support phase of a rollout (module
    docstring, 2.), or None when it has none long enough."""
    t = np.asarray(res.t)
    for first, last, foot in reversed(_phases(np.asarray(res.active), t)):
        if t[last] - t[first] < 2 * MIN_PHASE or last >= len(t) - 1:
            continue
        mid = 0.5 * (t[first] + t[last])
        i = first + int(np.argmin(np.abs(t[first:last + 1] - mid)))
        touching = (f"toe_{foot}", f"heel_{foot}")
        steps = sum(1 for e in res.events if e.kind == "strike" and e.t <= t[i])
        return WalkingStart(q=np.array(res.q[i], float), qdot=np.array(res.qdot[i], float),
                            touching=touching, foot=foot, t=float(t[i]), steps=steps)
    return None


def walking_start(*, gains: Any, initial: str, actuation: str = "joints", robot: str | None = None) -> WalkingStart:
    """The walking start of a gait (module docstring, 1. and 2.), computed once per process and
    arguments; NoGait (one line: what the settle walk did) when the gait does not walk `SETTLE` s
    on flat ground from `initial`."""
    # deferred: keeps the kernel stack (~40 ms) out of processes that only build or fake episodes (the fake CLI)
    from walktune.sim.kernels import Kernels

    # the pinned kernels are part of the key: a start settled on other kernels differs by round-off
    got = _settled(gains, initial, actuation, robot, Kernels._pin)
    if isinstance(got, str):
        raise NoGait(got)
    return got


@functools.lru_cache(maxsize=16)
def _settled(gains: Any, initial: str, actuation: str, robot: str | None, pin: Any) -> WalkingStart | str:
    """`walking_start`'s start, or the text of its NoGait (both cached; pin: the kernels pinned while
    it runs, `walktune.sim.kernels.Kernels.pinned`)."""
    biped = walktune.Biped.default()
    q0 = walktune.initial_state(initial, biped)
    touching = tuple(load_initial_states()[initial].contact) or None
    res = walktune.simulate(biped, gains, q0, duration=SETTLE, actuation=actuation, touching=touching,
                            robot=robot, seed=0, friction=math.inf)
    if res.status != Status.WALKING:
        why = f"{res.status}: {res.reason}" if res.reason else str(res.status)
        return f"no walking start: on flat ground from {initial} the gait did not walk {SETTLE:g} s ({why})"
    start = pick_state(res)
    if start is None:
        return (f"no walking start: the flat-ground walk from {initial} has no single-support phase with a"
                " flat stance foot")
    return start


def place_on(start: WalkingStart, terrain: Any, biped: Any) -> np.ndarray:
    """q (9,) of the start placed on `terrain` (module docstring, 3.): the same state moved along x
    to the first offset >= 0 where the stance toe and heel are at the same height of the profile,
    the swing foot above it by SWING_CLEARANCE (simulate then moves it along y onto the ground).
    terrain: None or a `walktune.ground.Terrain`; flat (or not profiled) ground keeps q as it is.
    ValueError when no such offset lies within 50 m."""
    q = np.array(start.q, float)
    if terrain is None or not getattr(terrain, "profiled", False):
        return q
    from scipy.optimize import brentq  # (imported here: only a profiled terrain needs it, once per process)
    pts = biped.points(q)
    toe, heel = (float(pts[name][0]) for name in start.touching)
    other = "l" if start.foot == "r" else "r"
    sw_x = np.array([pts[f"toe_{other}"][0], pts[f"heel_{other}"][0]], float)
    sw_y = np.array([pts[f"toe_{other}"][1], pts[f"heel_{other}"][1]], float)
    st_y = 0.5 * (float(pts[start.touching[0]][1]) + float(pts[start.touching[1]][1]))

    def chord(dx: float) -> float:
        return float(terrain.height(toe + dx) - terrain.height(heel + dx))

    def clear(dx: float) -> bool:
        base = float(terrain.height(heel + dx))  # the stance points' ground height after the y move
        return bool(np.all(sw_y - st_y + base - terrain.height(sw_x + dx) >= SWING_CLEARANCE))

    grid = np.arange(0.0, _REACH, _GRID)
    values = terrain.height(toe + grid) - terrain.height(heel + grid)
    if values[0] == 0.0 and clear(0.0):
        return q
    for k in np.flatnonzero(np.signbit(values[:-1]) != np.signbit(values[1:])):
        dx = float(brentq(chord, grid[k], grid[k + 1], xtol=1e-13, rtol=4 * np.finfo(float).eps))
        if math.isfinite(dx) and clear(dx):
            q[0] += dx
            return q
    raise ValueError(f"terrain {terrain.spec}: no place within {_REACH:g} m where the stance foot stands level"
                     " and the swing foot clears the ground")
