"""The return map P of a Poincare section: `ReturnMap`, `Crossing`, `BipedReturnMap`.

The generic code (`fixed_point`, `floquet`, `gsn`) needs only a callable
``P(z, disturbance=None) -> Crossing`` with `names` (the reduced
coordinates); `BipedReturnMap` is that map for walktune's simulator, used
as a black box (`walktune.simulate` from a post-impact state).

Sections (`Section`; `SECTIONS`, their values):
- ``stride`` (default): the state right after a right heel strike, to the
  state right after the next right heel strike (one stride, two steps);
  the strikes are landings (`walktune.sim.landings`): a heel that bounces
  and strikes again within its step crosses the section at its first strike;
- ``step``: right heel strike to the next left heel strike, mirrored left to
  right (`coordinates.mirror`), so that the image is again a right heel
  strike; a fixed point of it is a left-right symmetric gait, and for such a
  gait the stride map is P_step o P_step.

Gait indicators of a crossing (`Crossing.indicators`): ``step_length`` (m,
along the ground from the other foot's heel to the landing heel at the
strike), ``step_time`` (s, from the previous heel strike of either foot to
this one) and ``torso_angle`` (rad, th at the strike).
"""
from __future__ import annotations

import copy
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Protocol

import numpy as np

import walktune
from walktune.errors import SimulationError
from walktune.ground.terrain import Terrain
from walktune.sim.landings import landings
from walktune.sim.result import Push
from walktune.stability.coordinates import ReducedCoordinates, mirror

__all__ = ["SECTIONS", "INDICATORS", "Crossing", "ReturnMap", "BipedReturnMap", "Disturbance", "Section",
           "strikes_of"]


class Section(StrEnum):
    """The Poincare section of the return map (module docstring): a stride
    (right heel strike to the next) or a step (to the next left heel strike,
    mirrored)."""

    STRIDE = "stride"
    STEP = "step"

    @classmethod
    def of(cls, value: Section | str) -> Section:
        """The section named by a member or its value; ValueError (one line, the choices) otherwise."""
        try:
            return cls(value)
        except ValueError:
            raise ValueError(f"section = {value!r}: expected one of {', '.join(SECTIONS)}") from None


SECTIONS = tuple(s.value for s in Section)
INDICATORS = ("step_length", "step_time", "torso_angle")


@dataclass(frozen=True)
class Crossing:
    """The image of one application of the return map.

    ok: the section was reached; z: reduced state there (dim,), NaN if not ok;
    period: time to reach it, s; indicators: gait indicators (INDICATORS);
    reason: why not ok; q, qdot: (9,) the full post-impact state (None for
    models without one)."""

    ok: bool
    z: np.ndarray
    period: float = math.nan
    indicators: dict = field(default_factory=dict)
    reason: str = ""
    q: np.ndarray | None = None
    qdot: np.ndarray | None = None


class ReturnMap(Protocol):
    """What the generic analysis needs: names (dim,) and P(z) -> Crossing."""

    names: tuple[str, ...]

    def __call__(self, z: np.ndarray, disturbance: Disturbance | None = None) -> Crossing: ...


@dataclass(frozen=True)
class Disturbance:
    """A disturbance of magnitude `size` applied during one application of P.

    kind: 'push' (impulse on the torso CoM, N s, positive forward, spread over
    `duration` s from `t_start` s after the crossing) or 'floor' (height of
    the next foothold, m, positive up: a step up; a real step of the terrain)."""

    kind: str
    size: float
    t_start: float = 0.0
    duration: float = 0.05


def strikes_of(events, side: str, *, start: str | None = None) -> list:
    """The landings (`walktune.sim.landings`: a foot's first strike after the
    other foot's, not a re-strike of a bouncing heel) in which heel_<side>
    lands; start: the foot that landed last before the events ('r' for a
    rollout from the section; None: unknown)."""
    return landings(events, side, start=start)


def _previous_heel_landing(events, t: float) -> float:
    """Time of the last heel landing of either foot before t in a rollout
    from the section (0.0, the section's own strike, if none): the start of
    the step that ends at t."""
    before = [s.t for s in landings(events, start="r") if s.t < t - 1e-9]
    return before[-1] if before else 0.0


class BipedReturnMap:
    """P for the biped under walktune's simulator (module docstring).

    biped, gains, actuation ('joints' | 'ideal'), slope (rad); q_ref, qdot_ref
    (9,): a right-heel-strike post-impact state of the gait (fixes the active
    set and the reduced coordinates); period_guess: stride time, s: each
    rollout lasts 1.12 x the section's share of it + 0.05 s, or, when the
    strike is not reached by then, 1.6 x period_guess + 0.3 s; section: a
    `Section` (or its value, 'stride' or 'step').
    `calls` counts rollouts.
    """

    def __init__(self, *, biped, gains, actuation: str, q_ref, qdot_ref, period_guess: float,
                 section: Section | str = Section.STRIDE, slope: float = 0.0, simulate: Callable | None = None,
                 robot=None, friction: float = math.inf):
        section = Section.of(section)

        self.biped, self.gains, self.actuation = biped, gains, actuation
        self.section, self.slope = section, float(slope)
        self.coords = ReducedCoordinates(biped, q_ref, qdot_ref, section="heel_r", slope=slope)
        self.names, self.units = self.coords.names, self.coords.units
        self.period_guess = float(period_guess)
        self.touching = tuple(n for n in self.coords.active if n.startswith(("toe", "heel")))
        # fixed RK4 steps: an adaptive step sequence changes with z in jumps of
        # the local error, which central differences of the map would see
        self._simulate = simulate or functools.partial(walktune.simulate, options=walktune.SimOptions(
            integrator=walktune.Integrator.RK4), **({"robot": robot} if robot is not None else {}),
            **({"friction": friction} if math.isfinite(friction) else {}))
        self.robot = robot
        self.calls = 0

    @property
    def dim(self) -> int:
        return self.coords.dim

    def with_section(self, section: Section | str) -> BipedReturnMap:
        """This map (biped, gains, reduced coordinates, simulator, period guess) on another section; its own
        `calls` counter, from 0."""
        other = copy.copy(self)
        other.section = Section.of(section)
        other.calls = 0
        return other

    def rollout(self, z, duration: float, pushes: Sequence = (), terrain=None):
        """The simulator's RolloutResult from full(z) for `duration` s (on
        `terrain`, a `walktune.ground.Terrain` of steps along the ground
        line, or on the line itself)."""
        q, qd = self.coords.full(z)
        self.calls += 1
        extra = {} if terrain is None else {"terrain": terrain}
        return self._simulate(self.biped, self.gains, q, qdot0=qd, duration=duration, slope=self.slope,
                              actuation=self.actuation, pushes=tuple(pushes), touching=self.touching, **extra)

    def horizon(self) -> float:
        return 1.6 * self.period_guess + 0.3

    def __call__(self, z, disturbance: Disturbance | None = None) -> Crossing:
        z = np.asarray(z, float)
        nan = np.full(self.dim, np.nan)
        try:
            if disturbance is not None and disturbance.kind == "floor":
                return self._floor_crossing(z, disturbance.size)
            pushes = ()
            if disturbance is not None:
                if disturbance.kind != "push":
                    raise ValueError(f"disturbance kind {disturbance.kind!r}: expected 'push' or 'floor'")

                pushes = (Push(disturbance.t_start, disturbance.duration, disturbance.size / disturbance.duration),)
            side = "r" if self.section is Section.STRIDE else "l"
            # a short run first (the simulator cannot stop at the event): near
            # the fixed point the period changes by far less than 12 %
            share = 1.0 if self.section is Section.STRIDE else 0.5
            res = self.rollout(z, 1.12 * share * self.period_guess + 0.05, pushes)
            hits = strikes_of(res.events, side, start="r")
            if not hits and res.status == "walking":
                res = self.rollout(z, self.horizon(), pushes)
                hits = strikes_of(res.events, side, start="r")
        except SimulationError as exc:
            return Crossing(False, nan, reason=str(exc))
        if not hits:
            why = f"{res.status}: {res.reason}" if res.status != "walking" else f"no heel_{side} strike"
            return Crossing(False, nan, reason=f"{why} within {self.horizon():.2f} s")
        e = hits[0]
        step_time = e.t - _previous_heel_landing(res.events, e.t)
        return self._crossing(e.q, e.qdot, e.t, step_time, side)

    def _crossing(self, q, qd, t, step_time, side) -> Crossing:
        P = self.biped.points(q)
        other = "l" if side == "r" else "r"
        tdir = np.array([math.cos(self.slope), math.sin(self.slope)])
        ind = {"step_length": float(tdir @ (P[f"heel_{side}"] - P[f"heel_{other}"])),
               "step_time": float(step_time), "torso_angle": float(q[2])}
        if side == "l":
            q, qd = mirror(q, qd)
        if not self.coords.on_section(q, qd, tol=1e-6):
            return Crossing(False, np.full(self.dim, np.nan), t, ind,
                            reason="the contact set at the crossing differs from the section's", q=q, qdot=qd)
        return Crossing(True, self.coords.reduce(q, qd), float(t), ind, q=q, qdot=qd)

    # floor-height disturbance ------------------------------------------------
    def _floor_crossing(self, z, e: float) -> Crossing:
        """The next foothold raised by e (m; negative: lowered): a real step
        of the terrain (`walktune.ground`, steps:e@X along the ground line),
        its edge X halfway between the trailing foot's toe and the landing
        heel at the undisturbed strike, so that the landing heel strikes the
        raised floor in the simulator (its impact of eq. (5) on it) while the
        trailing foot stays on the old level. At that strike the state is
        lowered by e (the floor is now at the new level) and the trailing
        foot's contact re-solved on that level by the reduced coordinates
        (first order in e: it treats the trailing foot as raised with the floor)."""

        side = "r" if self.section is Section.STRIDE else "l"
        other = "l" if side == "r" else "r"
        share = 1.0 if self.section is Section.STRIDE else 0.5
        duration = 1.12 * share * self.period_guess + 0.05
        ref = strikes_of(self.rollout(z, duration).events, side, start="r")
        if not ref:
            return Crossing(False, np.full(self.dim, np.nan), reason=f"no heel_{side} strike on level ground")
        P = self.biped.points(ref[0].q)
        tdir = np.array([math.cos(self.slope), math.sin(self.slope)])
        edge = 0.5 * float(tdir @ P[f"toe_{other}"] + tdir @ P[f"heel_{side}"])
        step = Terrain(kind="steps", steps=((float(e), edge),))
        try:
            res = self.rollout(z, duration, terrain=step)
            hits = strikes_of(res.events, side, start="r")
            if not hits and res.status == "walking":
                res = self.rollout(z, self.horizon(), terrain=step)
                hits = strikes_of(res.events, side, start="r")
        except SimulationError as exc:
            return Crossing(False, np.full(self.dim, np.nan), reason=str(exc))
        if not hits:
            why = f"{res.status}: {res.reason}" if res.status != "walking" else f"no heel_{side} strike"
            return Crossing(False, np.full(self.dim, np.nan), reason=f"floor step {e:g} m: {why}")
        hit = hits[0]
        q, qd = hit.q.copy(), hit.qdot.copy()
        n = np.array([-math.sin(self.slope), math.cos(self.slope)])
        q[0:2] -= e * n
        step_time = hit.t - _previous_heel_landing(res.events, hit.t)
        # the trailing foot is re-solved on the new level: project onto the section
        if side == "l":
            qm, qdm = mirror(q, qd)
        else:
            qm, qdm = q, qd
        try:
            qp, qdp = self.coords.full(self.coords.reduce(qm, qdm))
        except SimulationError as exc:
            return Crossing(False, np.full(self.dim, np.nan), reason=str(exc))
        if side == "l":
            qp, qdp = mirror(qp, qdp)
        return self._crossing(qp, qdp, hit.t, step_time, side)
