"""What precedes a fall: a rollout read step by step (`step_rows`), and an
episode walked with its rollouts kept (`walk_recorded`).

A step here runs from one landing (`walktune.sim.landings`: a heel strike
whose previous heel strike was the other foot's) to the next landing, or to
the end of the rollout. The landing foot is the step's stance leg, the
other its swing leg (in double support at the step's start it is the
trailing leg pushing off). Per step, `StepRow` holds:

- the time each hip spends at the robot profile's torque limit (the stance
  leg's hip, the swing leg's hip) and the most any knee or ankle spends
  there: |u| >= L(u, omega) - AT_LIMIT_TOL, L of
  `walktune.robot.headroom.torque_limit` (the peak torque and the
  torque-speed line), each sample weighted by the time to the next sample
  (the rule of `headroom`'s at_limit);
- the swing toe's clearance: its least height above the ground (the
  terrain's `gap`, along the normal; flat ground: the toe's y) while the
  swing foot is off the ground (leg state 3 or 4) and its toe is more than
  `CLEARANCE_MARGIN` m beyond where the swing began and short of its
  farthest x (the travel, not the lift-off and the landing themselves);
- the step length (the landing heel's x minus the previous landing heel's),
  the torso pitch range (th, deg) and the torso centre of mass's mean speed
  along x.

`walk_recorded` walks one `walktune.robustness.episodes.Episode` exactly as
`walk` does (the same pinned kernels, so the same steps and the same end)
and returns its result with every rollout of its chain and the episode
time at which each began.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from walktune.robot.headroom import AT_LIMIT_TOL, joint_rates, torque_limit
from walktune.sim.landings import foot_of, landings

__all__ = ["CLEARANCE_MARGIN", "StepRow", "episode_terrain", "step_rows", "walk_recorded"]

#: m: the swing toe's clearance is read where its x is this far beyond the swing's start and short of its farthest x
CLEARANCE_MARGIN = 0.15
_HIP = {"r": 0, "l": 3}              # u's columns (right hip, knee, ankle, left hip, knee, ankle)
_LEG = {"r": 0, "l": 1}              # leg_states' columns


@dataclass(frozen=True)
class StepRow:
    """One step of a rollout (module docstring).

    t: s, the landing (rollout time); foot: 'r' | 'l', the landing foot
    (the step's stance leg); duration: s, to the next landing or the
    rollout's end; stance_hip_at_limit, swing_hip_at_limit: s, the time
    the stance leg's and the swing leg's hip torque is at its limit;
    knee_ankle_at_limit: s, the most of any knee or ankle; clearance: m,
    the swing toe's least height over the ground during its travel (nan
    when the swing foot did not travel); step_length: m, this landing
    heel's x minus the previous landing heel's (nan for the first);
    torso_min, torso_max: deg, the torso angle th (upright 90); speed: m/s,
    the torso centre of mass's x advance over the step / duration.
    """

    t: float
    foot: str
    duration: float
    stance_hip_at_limit: float
    swing_hip_at_limit: float
    knee_ankle_at_limit: float
    clearance: float
    step_length: float
    torso_min: float
    torso_max: float
    speed: float


def step_rows(result: Any, *, biped: Any, robot: Any, terrain: Any = None, start: str | None = None
              ) -> list[StepRow]:
    """The `StepRow`s of a rollout `result` (`walktune.RolloutResult`), in time order.

    biped: `walktune.Biped` (its `points`); robot: the `RobotProfile` whose
    limits the torques are read against; terrain: the rollout's
    `walktune.ground.terrain.Terrain` (None: flat ground, y = 0); start:
    the foot whose heel landed last before the rollout (`landings`'
    start). Samples before the first landing belong to no row."""
    t = np.asarray(result.t, dtype=float)
    if t.size < 2:
        return []
    q, u = np.asarray(result.q, dtype=float), np.asarray(result.u, dtype=float)
    legs = np.asarray(result.leg_states)
    dts = np.diff(t, append=t[-1])                      # sample i stands for [t_i, t_i+1)
    limit = torque_limit(u, joint_rates(result.qdot), robot=robot)
    at = np.abs(u) >= limit - AT_LIMIT_TOL
    pts = _feet(biped, q)
    marks = [(float(e.t), str(foot_of(e))) for e in landings(result.events, start=start)]
    rows: list[StepRow] = []
    prev_heel = math.nan
    for k, (ta, foot) in enumerate(marks):
        tb = marks[k + 1][0] if k + 1 < len(marks) else float(t[-1])
        sel = (t >= ta) & (t < tb) if k + 1 < len(marks) else (t >= ta)
        if not sel.any():
            continue
        other = "l" if foot == "r" else "r"
        w = dts[sel]
        hips_at = at[sel]
        knee_ankle = [c for c in range(6) if c not in (0, 3)]
        i0 = int(np.flatnonzero(sel)[0])
        heel = float(pts["heel_" + foot][0, i0])
        rows.append(StepRow(
            t=ta, foot=foot, duration=tb - ta,
            stance_hip_at_limit=float(w @ hips_at[:, _HIP[foot]]),
            swing_hip_at_limit=float(w @ hips_at[:, _HIP[other]]),
            knee_ankle_at_limit=float(max(w @ hips_at[:, c] for c in knee_ankle)),
            clearance=_clearance(pts, legs, sel, other, terrain),
            step_length=heel - prev_heel,
            torso_min=float(np.degrees(q[sel, 2].min())), torso_max=float(np.degrees(q[sel, 2].max())),
            speed=float((q[sel, 0][-1] - q[i0, 0]) / (tb - ta)) if tb > ta else math.nan,
        ))
        prev_heel = heel
    return rows


def _feet(biped: Any, q: np.ndarray) -> dict[str, np.ndarray]:
    """(2, N) m: the toes' and heels' world positions at every sample (`Biped.points`, one sample a call)."""
    names = ("toe_r", "heel_r", "toe_l", "heel_l")
    out = {n: np.empty((2, len(q))) for n in names}
    for i, qi in enumerate(q):
        p = biped.points(qi)
        for n in names:
            out[n][:, i] = p[n]
    return out


def _clearance(pts: dict[str, np.ndarray], legs: np.ndarray, sel: np.ndarray, side: str, terrain: Any) -> float:
    """m: the swing toe's least ground clearance during its travel (module docstring); nan without one."""
    swing = sel & np.isin(legs[:, _LEG[side]], (3, 4))
    if not swing.any():
        return math.nan
    px, py = pts["toe_" + side][0, swing], pts["toe_" + side][1, swing]
    travel = (px > px[0] + CLEARANCE_MARGIN) & (px < px.max() - CLEARANCE_MARGIN)
    if not travel.any():
        return math.nan
    gap = py[travel] if terrain is None else terrain.gap(px[travel], py[travel])
    return float(np.min(gap))


def episode_terrain(episode: Any) -> Any:
    """The `Terrain` of an episode's draw (None on flat ground)."""
    from walktune.robustness.episodes import _world

    return _world(episode).get("terrain")


def walk_recorded(episode: Any) -> tuple[Any, list[tuple[float, Any]]]:
    """(EpisodeResult, [(episode time s at which the rollout began, RolloutResult), ...]): `walk(episode)`
    with its chain of rollouts kept (module docstring)."""
    from walktune.robustness.episodes import walk

    kept: list[tuple[float, Any]] = []
    return walk(episode, keep=kept), kept
