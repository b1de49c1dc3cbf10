"""One rollout: the one event loop over the compiled driver.

The driver (`walktune.sim.adaptive`, `walktune/codegen/driver.c`) steps the
current mode's flow in C, Dormand-Prince 5(4) with error control (the
default) or fixed classical RK4 steps of `SimOptions.dt`
(`Integrator.RK4`), until a stop time (a push edge, the metrics window's
start for DP5, the end), an event (located in C), a full sample buffer or
divergence, and returns here. At an event `Switching.handle` applies the
reset (`walktune.sim.events`); the record becomes the result in
`walktune.sim.assemble`. `tracing` collects what the exact derivatives
replay (`walktune.stability.sensitivity.stride`).
"""
from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from walktune import interrupt
from walktune.codegen.integrator import MULTI
from walktune.ground.terrain import Terrain
from walktune.plant.layout import AUX, GUARDS, NX
from walktune.plant.variant import Actuation
from walktune.errors import ConfigError
from walktune.robot import RobotProfile
from walktune.sim.adaptive import NZ, Code, Workspace
from walktune.sim.assemble import assemble
from walktune.sim.events import Switching
from walktune.sim.flow import Flow
from walktune.sim.kernels import Kernels
from walktune.sim.metrics import window
from walktune.sim.options import Integrator, SimOptions
from walktune.sim.result import Push, RolloutResult
from walktune.sim.run_length import MAX_SAMPLES
from walktune.sim.sampled import SAMP, samp_vector
from walktune.sim.samples import Samples
from walktune.sim.status import Ended, Status

__all__ = ["Rollout", "tracing"]

#: while `tracing`: the list each rollout's trace is appended to
_traces: list[dict[str, Any]] | None = None
#: samples per call of the driver with Dormand-Prince steps (between two `Rollout.checkpoint`s)
_CALL_SAMPLES = 512


def _forces_finite(aux: np.ndarray) -> bool:
    """Whether an aux vector's forces are finite: eq. (7)'s multipliers and the feet's friction forces."""
    return bool(np.isfinite(AUX.get(aux, "lam")).all() and np.isfinite(AUX.get(aux, "f_t")).all())


@contextlib.contextmanager
def tracing() -> Iterator[list[dict[str, Any]]]:
    """Inside, every RK4 rollout appends its trace to the yielded list: a dict
    with the initial p, variant and mode ("p0", "variant0", "mode0"), how it
    ended ("ended") and per event (in the order of `RolloutResult.events`)
    the entry of `Switching.handle`: its time, the samples recorded before
    it (the driver's steps, the located state last), where the driver
    located it, p and variant before it, the modes, arrivals and the states
    around the reset (`walktune.stability.sensitivity.stride` replays the
    steps and resets from it)."""
    global _traces
    outer, _traces = _traces, []
    try:
        yield _traces
    finally:
        _traces = outer


class Rollout:
    """One rollout: owns its flow, its `Switching` (mode, arming, events) and
    its `Samples`; `run()` carries it out and returns the result."""

    def __init__(self, biped: Any, gains: Any, *, actuation: Actuation, slope: float, pushes: tuple[Push, ...],
                 controller_model: Any, options: SimOptions, duration: float, x0: np.ndarray,
                 terrain: Terrain | None = None, robot: RobotProfile | None = None, seed: int = 0,
                 friction: float = math.inf):
        self.fixed = options.integrator is Integrator.RK4
        self.biped = biped
        self.actuation = actuation
        self.slope = slope
        self.terrain = terrain
        self.opt = options
        self.duration = duration
        self.x0 = x0
        sampled = robot is not None and robot.sampled
        self.flow = Flow(biped, gains, actuation=actuation, slope=slope, baumgarte=options.baumgarte,
                         h_min=options.h_min, blend_states=options.blend_states,
                         err=None if controller_model is None else controller_model.entries(),
                         sliding=options.sliding, terrain=terrain,
                         actuators=robot.kernel_entries() if robot is not None and (
                             robot.has_actuator_model or sampled) else None,
                         sampled=sampled, friction=friction)
        self.friction = friction
        # the sampled controller's state, kept by the compiled driver between its calls
        self.samp = samp_vector(robot, seed) if robot is not None and sampled else None
        #: the contact interrupt samples at once and its torques act at once: the mode is selected again under them
        self.at_once = self.samp is not None and robot is not None and robot.sampling.contact_trigger == 0.0 \
            and robot.sampling.delay == 0.0
        if robot is not None and self.samp is not None:
            if self.fixed:
                raise ConfigError(f"robot {robot.name}: a sampled controller runs in the adaptive integrator only "
                                  "(not integrator='rk4' or dt=...)")
            problem = robot.sampled_problem(terrain=None if terrain is None else terrain.spec,
                                            model_error=controller_model is not None)
            if problem is not None:
                raise ConfigError(f"robot {robot.name}: {problem}")
            if math.isfinite(friction):
                raise ConfigError(f"robot {robot.name}: a sampled controller with Coulomb friction "
                                  f"(friction = {friction:g}) is not simulated yet")
        self.pushes = pushes
        #: the trace of `tracing` (None: not traced)
        self.trace: dict[str, Any] | None = None if _traces is None or not self.fixed else {"events": []}
        self.switching = Switching(self.flow, biped=biped, slope=slope, options=options,
                                   sliding=actuation == Actuation.JOINTS and self.samp is None,
                                   drift_gap=0.0 if self.fixed else options.touch_gap, samp=self.samp,
                                   trace=self.trace, friction=friction)
        self.inconsistent_time = 0.0
        self.accepted = 0
        self.wall0 = time.perf_counter()
        self.compile0 = Kernels.compile_seconds
        if self.fixed:  # a sample per step: the buffers hold the whole run
            n_max = int(duration / options.dt * 1.05) + 2 * options.max_events + 10
            self.samples = Samples(n_max, n_max)
        else:  # samples at the accepted steps: grown on demand up to a budget
            # (a sampled controller ends a step at each sample instant and each delayed arrival)
            rate = robot.sampling.rate if robot is not None and robot.sampled else 0.0
            per_s = max(1e4, 2.2 * rate) if math.isfinite(rate) else 1e4
            self.samples = Samples(int(duration / 2e-3) + 2 * options.max_events + 10,
                                   int(min(duration * per_s, MAX_SAMPLES)) + 2 * options.max_events + 10)

    # the one hook point of the loop -----------------------------------------
    def checkpoint(self, t: float) -> None:
        """Called once per call of the driver (each pass of the loop): the
        wall-time budget (compilation excluded), and SIGINT/SIGTERM: a
        pending interrupt stops the rollout here, between driver calls
        (`walktune.interrupt`)."""
        interrupt.check()
        wall = time.perf_counter() - self.wall0 - (Kernels.compile_seconds - self.compile0)
        if wall > self.opt.max_wall:
            raise Ended(Status.BUDGET, f"wall-time budget of {self.opt.max_wall} s exhausted at t = {t:.3f} s")

    def set_push(self, t: float) -> None:
        fx = fy = 0.0
        for ps in self.pushes:
            if ps.t_start - 1e-12 <= t < ps.t_start + ps.duration - 1e-12:
                fx += ps.fx
                fy += ps.fy
        self.flow.set_push(fx, fy)

    def _stops(self) -> list[float]:
        """The driver's stop times (s): the push edges within the run, the
        metrics window's start (DP5: a sample there), the end."""
        duration = self.duration
        stops = {b for ps in self.pushes for b in (ps.t_start, ps.t_start + ps.duration) if 0 < b < duration}
        start = window(duration)[0]
        if not self.fixed and 0 < start < duration:
            stops.add(start)
        return sorted(stops) + [duration]

    def _workspace(self, spaces: dict[int, Workspace]) -> Workspace:
        """This rollout's workspace of the current mode's driver (its options set once)."""
        drv = self.flow.driver(fixed=self.fixed)
        ws = spaces.get(id(drv))
        if ws is None:
            opt = self.opt
            ws = spaces[id(drv)] = drv.workspace()
            io = ws.io
            io.rtol, io.atol, io.hmax = opt.rtol, opt.atol, opt.hmax
            io.hmin, io.vmax, io.wtol = 1e-10, 1e3, opt.wtol
            io.atol_rate = opt.atol if opt.atol_rate is None else opt.atol_rate
            io.dt = opt.dt if self.fixed else 0.0
            io.multi = MULTI if self.fixed and opt.multi_step else 0
            io.has_prev = 0
        return ws

    def _triggered_sample(self, t: float, h: float, z: np.ndarray, spaces: dict[int, Workspace]) -> None:
        """After an event at t (s), state z (NZ, the state after the reset): the sampled controller's
        sample at once (`Sampling.contact_trigger` 0, no delay), taken by a call of the driver that
        stops where it starts (its loop senses the state after a contact event first, writing the
        torques into p, and steps nothing), then the mode selected again under those torques
        (`Switching.reselect`); a changed mode is a contact event of its own: again, until the mode
        stands (the chattering budget bounds it)."""
        sw, S = self.switching, self.samples
        assert self.samp is not None
        last_act, latch = SAMP.index("last_act"), SAMP.index("latch")
        while int(self.samp[last_act]) != sw.mode.act or self.samp[latch] != 0.0:
            if S.room < 2:
                S.grow()
            io = self._workspace(spaces).io
            io.t, io.h, io.t_stop = t, h, t
            io.nmax = min(S.room, _CALL_SAMPLES)
            io.fresh, io.record_start, io.has_prev = 1, 0, 0
            io.entry_inconsistent = int(sw.entry_inconsistent)
            io.inconsistent_time = self.inconsistent_time
            io.act = sw.mode.act
            io.accepted = 0
            armed, thr = sw.arming(sw.selected_guards)
            code = self._workspace(spaces).run_sampled(z, self.flow.p, thr, armed, S.T, S.Z, S.AUXS, S.n, self.samp)
            if code != Code.STOP or io.n != 0 or io.t != t:
                raise RuntimeError(f"walktune's compiled driver stepped at a triggered sample (code {int(code)}, "
                                   f"{io.n} samples, t = {io.t:.6f} s, not {t:.6f} s)")
            if not sw.reselect(t, z[:NX]):
                break

    def _defined_event_sample(self, x: np.ndarray) -> None:
        """The sample just recorded at an event (the state before the reset, its aux from the driver
        in the mode before it) from the side where the mode's forces are defined: where the old
        mode's eq. (7) forces are not finite there (its contact problem with friction has no solution
        at the event's state, the KKT matrix singular: a slip event located at the pole its stick
        guard's force crosses through), its aux is the new mode's at the state after the reset x
        (18,), the forces that mode starts with, and the sample is labelled with the new mode; its
        state stays the one before the reset (what `tracing`'s replay reads). Finite forces, or none
        on either side, leave it as the driver recorded it."""
        S, row = self.samples, self.samples.n - 1
        if _forces_finite(S.AUXS[row]):
            return
        aux = self.flow.evaluate_current(x)[1]
        if _forces_finite(aux):
            mode = self.switching.mode
            S.AUXS[row], S.ACT[row], S.FWD[row] = aux, mode.act, mode.fwd

    # the loop -----------------------------------------------------------------
    def _loop(self) -> None:
        opt, flow, sw, S, duration, fixed = self.opt, self.flow, self.switching, self.samples, self.duration, self.fixed
        x, t = self.x0, 0.0
        stops = self._stops()
        bi = 0
        self.set_push(0.0)
        sw.set_mode(sw.select(x, 0.0), x)
        if self.trace is not None:
            self.trace.update(p0=flow.p.copy(), variant0=flow.variant, mode0=sw.mode)
        armed, thr = sw.arming(flow.evaluate_current(x)[0])
        z = np.zeros(NZ)
        z[:NX] = x
        h = min(opt.hmax, 1e-3)
        fresh = True  # DP5: z or p changed (dz/dt at z again, z recorded first)
        prev: Workspace | None = None  # fixed steps: the workspace that holds the last step (None after an event)
        spaces: dict[int, Workspace] = {}  # id(driver) -> this rollout's Workspace of it
        while True:
            self.checkpoint(t)
            while stops[bi] <= t + 1e-12 and bi < len(stops) - 1:
                bi += 1
                self.set_push(t)
                fresh = True
            if t >= duration - 1e-12 and (fixed or not fresh):
                break
            if S.room < 2:
                S.grow()
            ws = self._workspace(spaces)
            io = ws.io
            io.t, io.h, io.t_stop = t, h, stops[bi]
            # (fixed steps: all the room, as the run rule of io.multi counts on it)
            io.nmax = S.room if fixed else min(S.room, _CALL_SAMPLES)
            io.fresh = io.record_start = int(fresh and not fixed)
            io.has_prev = int(prev is ws)
            io.entry_inconsistent = int(sw.entry_inconsistent)
            io.inconsistent_time = self.inconsistent_time
            io.act = sw.mode.act
            io.accepted = 0
            if self.samp is not None:  # the sampled controller: its loop over the samples runs in C
                code = ws.run_sampled(z, flow.p, thr, armed, S.T, S.Z, S.AUXS, S.n, self.samp)
            else:
                code = ws.run(z, flow.p, thr, armed, S.T, S.Z, S.AUXS, S.n)
            S.written(io.n, sw.mode)
            self.accepted += io.accepted
            t, h = io.t, io.h
            self.inconsistent_time = io.inconsistent_time
            fresh = False
            prev = ws if io.has_prev else None
            if code in (Code.STOP, Code.FULL):
                continue
            if code == Code.DIVERGED:
                raise Ended(Status.DIVERGED, f"state diverged at t = {t:.3f} s")
            if code == Code.STEP_TOO_SMALL:
                raise Ended(Status.DIVERGED, f"step size below 1e-10 s at t = {t:.4f} s (no finite solution)")
            if code != Code.EVENT:
                raise RuntimeError(f"walktune's compiled driver failed (code {int(code)}) at t = {t:.4f} s")
            ev, first = ws.ev, io.fired
            t0 = io.t_prev if fixed else t  # the start of the step the event was located in
            t = io.t_event
            ze = ev[:NZ].copy()
            ge = ev[NZ:NZ + GUARDS.size].copy()
            located = None
            recorded = False
            if first >= 0:  # located in a step (else: at a fixed step's start, right after a mode's entry)
                located = (t0, io.tau, first)
                ge[first] = min(ge[first], -2 * sw.thr[first])  # the guard that fired
                if opt.record_events:
                    S.record(t, ze, ev[NZ + GUARDS.size:], sw.mode)  # the state before the reset, at the event
                    recorded = True
            x = sw.handle(t, ze[:NX], ge, n=S.n, located=located)
            if recorded:
                self._defined_event_sample(x)
            z = ze
            z[:NX] = x
            if self.at_once:  # the contact interrupt's sample at once, then the mode under its torques
                self._triggered_sample(t, h, z, spaces)
            armed, thr = sw.arming(sw.selected_guards)
            fresh = True
            prev = None
        if fixed:  # the final state (the fixed steps record each step's start)
            S.record(t, z[:NX].copy(), flow.evaluate_current(z[:NX])[1], sw.mode)

    def _direction(self) -> float:
        """rad: the ground's mean direction, along which speed and distance are measured."""
        return self.slope + (math.atan(self.terrain.grade) if self.terrain is not None else 0.0)

    def _terrain_spec(self) -> str:
        """The ground walked, as a terrain spec (a bare `slope` as slope:DEG)."""
        if self.terrain is not None and self.terrain.kind != "flat":
            return self.terrain.spec
        return f"slope:{math.degrees(self.slope):g}" if self.slope else "flat"

    def run(self) -> RolloutResult:
        """Carry out the rollout; the result's status is decided by `decide_status`."""
        ended = None
        try:
            self._loop()
        except Ended as end:
            ended = (end.status, end.reason)
        if not self.fixed:
            self.flow.request_special()
        if self.trace is not None and _traces is not None:
            self.trace["ended"] = ended
            _traces.append(self.trace)
        t_end = float(self.samples.T[self.samples.n - 1]) if self.samples.n else 0.0
        return assemble(self.biped, self.samples, self.switching, ended=ended, actuation=self.actuation,
                        duration=self.duration, direction=self._direction(), terrain=self._terrain_spec(),
                        work=not self.fixed, inconsistent_time=self.inconsistent_time, wall0=self.wall0,
                        dt=t_end / self.accepted if not self.fixed and self.accepted else self.opt.dt,
                        friction=self.friction)
