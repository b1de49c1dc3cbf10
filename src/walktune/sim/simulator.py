"""The event-driven hybrid simulator, `simulate`.

Three parts, as in a hybrid system, each in its own module:
- flow (`walktune.sim.flow`): the current mode's compiled flow (eq. (7)
  with the mode's rows; Q_d of eq. (16) in `ideal`, E u with u of eq. (15)
  in `joints`), stepped by Dormand-Prince 5(4) with error control in
  compiled C between events (`walktune.sim.adaptive`; the default), or by
  fixed RK4 steps (`SimOptions(integrator=Integrator.RK4)`, `simulate(dt=...)`);
- guards (`walktune.sim.guards`): per constraint, its gap while free and its
  force while held; the sliding blends; the fall guards. An event is located
  in time (Illinois' regula falsi on the step length, on the dense output of
  the adaptive step), not only at the next step;
- reset (`walktune.sim.reset`): plastic impacts of eq. (5) at touch-downs and
  knee-stop arrivals, then a consistent mode (`walktune.sim.modes`).

Falls, divergence, chattering and the step/time budget end the rollout with a
status and reason (`walktune.sim.status`); nothing a parameter set does can
hang it.
"""
from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import time

import numpy as np

from walktune import interrupt
from walktune.codegen.integrator import MULTI
from walktune.controller.leg_state import leg_state
from walktune.controller.model_error import ControllerModel
from walktune.ground.terrain import Terrain
from walktune.plant.layout import AUX, GUARDS, NX
from walktune.plant.mode import Mode
from walktune.plant.variant import Actuation
from walktune.errors import ConfigError
from walktune.robot import RobotProfile, load_robot
from walktune.sim.sampled import SAMP, samp_vector
from walktune.sim import guards as G
from walktune.sim import reset
from walktune.sim.adaptive import NZ, Code
from walktune.sim.flow import Flow
from walktune.sim.initial import settle_on_ground
from walktune.sim.kernels import Kernels
from walktune.sim.metrics import measure, metrics_of, window
from walktune.sim.options import Integrator, SimOptions
from walktune.sim.result import Event, RolloutResult
from walktune.sim.run_length import MAX_SAMPLES, run_length_problem
from walktune.sim.status import Status, decide_status

__all__ = ["Integrator", "SimOptions", "simulate", "tracing"]

_CONTACT = GUARDS.slice("contact")
#: bit i of constraint i (CONSTRAINTS order), to test which are free in a mode
_FREE_BITS = np.array([1 << i for i in range(6)])

log = logging.getLogger(__name__)
#: while `tracing`: the list each rollout's trace is appended to
_traces: list | None = None


@contextlib.contextmanager
def tracing():
    """Inside, every RK4 rollout appends its trace to the yielded list: a dict
    with the initial p and variant ("p0", "variant0") and per event (in the
    order of `RolloutResult.events`) the entry of `_Rollout.handle`
    (`walktune.stability.sensitivity.stride` replays the steps and resets from it)."""
    global _traces
    outer, _traces = _traces, []
    try:
        yield _traces
    finally:
        _traces = outer


class _End(Exception):
    """Ends a rollout early with a status and reason."""

    def __init__(self, status: Status, reason: str):
        super().__init__(reason)
        self.status, self.reason = status, reason


class _Rollout:
    """One rollout: owns its flow, mode, guards' arming, events, counters and
    trajectory buffers; `run()` carries it out and returns the result."""

    def __init__(self, biped, gains, *, actuation: str, slope: float, pushes: tuple, controller_model,
                 options: SimOptions, duration: float, x0: np.ndarray, terrain: Terrain | None = None,
                 robot: RobotProfile | None = None, seed: int = 0, friction: float = math.inf):
        self.adaptive = options.integrator is Integrator.DP5
        self.biped = biped
        self.actuation = actuation
        self.slope = slope
        self.terrain = terrain
        self.opt = options
        self.duration = duration
        self.x0 = x0
        self.flow = Flow(biped, gains, actuation=actuation, slope=slope, baumgarte=options.baumgarte,
                         h_min=options.h_min, blend_states=options.blend_states,
                         err=None if controller_model is None else controller_model.entries(),
                         sliding=options.sliding, terrain=terrain,
                         actuators=robot.kernel_entries() if robot is not None and (
                             robot.has_actuator_model or robot.sampled) else None,
                         sampled=robot is not None and robot.sampled, friction=friction)
        self.friction = friction
        self.robot = robot
        # the sampled controller's state, kept by the compiled driver between its calls
        self.samp = samp_vector(robot, seed) if robot is not None and robot.sampled else None
        if self.samp is not None and not self.adaptive:
            raise ConfigError(f"robot {robot.name}: a sampled controller runs in the adaptive integrator only "
                              "(not integrator='rk4' or dt=...)")
        if self.samp is not None and controller_model is not None:
            raise ConfigError(f"robot {robot.name}: a sampled controller with a wrong controller model is not "
                              "simulated")
        if self.samp is not None and terrain is not None and terrain.profiled:
            raise ConfigError(f"robot {robot.name}: a sampled controller on terrain {terrain.spec} is not simulated"
                              " yet (its controller's model is of the straight ground line): use a profile without"
                              " sampling, or flat / slope:DEG ground")
        if self.samp is not None and math.isfinite(friction):
            raise ConfigError(f"robot {robot.name}: a sampled controller with Coulomb friction (friction = {friction:g})"
                              " is not simulated yet")
        self.pushes = pushes
        self.breakpoints = sorted({b for ps in pushes for b in (ps.t_start, ps.t_start + ps.duration)})
        self.mode = Mode(0)
        self.thr = G.thresholds(0)
        self.armed = np.ones(GUARDS.size, dtype=bool)
        self.events: list[Event] = []
        self.n_impacts = 0
        self.impact_ratio = math.nan  # the largest impact friction ratio so far (`reset.impact_friction_ratio`)
        self.inconsistent = 0
        self.inconsistent_time = 0.0
        self.entry_inconsistent = False
        self.wall0 = time.perf_counter()
        self.compile0 = Kernels.compile_seconds
        if self.adaptive:  # samples at the accepted steps: grown on demand up to a budget
            n_max = int(duration / 2e-3) + 2 * options.max_events + 10
            # (a sampled controller ends a step at each sample instant and each delayed arrival)
            rate = robot.sampling.rate if robot is not None and robot.sampled else 0.0
            per_s = max(1e4, 2.2 * rate) if math.isfinite(rate) else 1e4
            self.n_cap = int(min(duration * per_s, MAX_SAMPLES)) + 2 * options.max_events + 10
        else:
            n_max = int(duration / options.dt * 1.05) + 2 * options.max_events + 10
            self.n_cap = n_max
        self.n_max = n_max
        self.T = np.empty(n_max)
        self.Z = np.zeros((n_max, NZ))  # state and work integrals (`walktune.sim.adaptive`)
        self.X = self.Z[:, :NX]
        self.AUXS = np.empty((n_max, AUX.size))
        self.ACT = np.empty(n_max, dtype=np.int64)
        self.FWD = np.empty(n_max, dtype=np.int64)
        self.n = 0
        self.accepted = 0
        #: the trace of `tracing` (None: not traced); _located: the last event's location (x0, t0, tau, guard)
        self.trace: dict | None = None if _traces is None or self.adaptive else {"events": []}
        self._located = None

    def _grow(self) -> None:
        """Double the sample buffers (adaptive steps), or end at the step budget."""
        if self.n_max >= self.n_cap:
            raise _End(Status.BUDGET, f"step budget ({self.n_cap} steps) exhausted at t = {self.T[self.n - 1]:.3f} s")
        n_max = min(2 * self.n_max, self.n_cap)
        for name in ("T", "Z", "AUXS", "ACT", "FWD"):
            old = getattr(self, name)
            new = np.zeros((n_max,) + old.shape[1:], dtype=old.dtype)
            new[:self.n] = old[:self.n]
            setattr(self, name, new)
        self.X = self.Z[:, :NX]
        self.n_max = n_max

    # the one hook point of the loop -----------------------------------------
    def checkpoint(self, t: float) -> None:
        """Called once per batch of kernel calls (each pass of the loop): the
        wall-time budget (compilation excluded), and SIGINT/SIGTERM: a
        pending interrupt stops the rollout here, between kernel calls
        (`walktune.interrupt`)."""
        interrupt.check()
        wall = time.perf_counter() - self.wall0 - (Kernels.compile_seconds - self.compile0)
        if wall > self.opt.max_wall:
            raise _End(Status.BUDGET, f"wall-time budget of {self.opt.max_wall} s exhausted at t = {t:.3f} s")

    # modes ------------------------------------------------------------------
    def set_mode(self, mode: Mode, x: np.ndarray) -> None:
        self.flow.set_mode(mode, x)
        self.mode = mode
        # a held constraint's guard is its force (N), a free one's its gap (m, rad)
        self.thr = G.thresholds(mode.act)

    def set_push(self, t: float) -> None:
        fx = fy = 0.0
        for ps in self.pushes:
            if ps.t_start - 1e-12 <= t < ps.t_start + ps.duration - 1e-12:
                fx += ps.fx
                fy += ps.fy
        self.flow.set_push(fx, fy)

    def select(self, x: np.ndarray, t: float) -> Mode:
        """A consistent mode for x (`walktune.sim.reset.select_mode`); an
        inconsistent one is counted and its violated guards disarmed."""
        geo = self.flow.geometry(x)
        cand = reset.candidates(AUX.get(geo, "gap"), AUX.get(geo, "gap_rate"), touch_gap=self.opt.touch_gap,
                                touch_vel=self.opt.touch_vel)
        sel = reset.select_mode(self.flow.evaluate, x, cand, reset.forward_legs(AUX.get(geo, "ahead")),
                                sliding=self.actuation == Actuation.JOINTS and self.samp is None,
                                max_sliding=self.opt.max_sliding,
                                prefer=self.opt.prefer, resolution=self.opt.sliding, friction=self.friction)
        if sel.mode is None:
            raise _End(Status.DIVERGED, f"no contact mode can be evaluated at t = {t:.4f} s")
        self.entry_inconsistent = not sel.consistent
        if not sel.consistent:
            log.debug("no consistent mode at t=%.5f (cand %s); least violation %.3g", t, cand, sel.violation)
            self.inconsistent += 1
        self._selected_guards = sel.guards
        return sel.mode

    # events -----------------------------------------------------------------
    def locate(self, x0: np.ndarray, h0: float, viol: list[int]) -> tuple[float, np.ndarray, int]:
        def advance(tau):  # one probe call: the state after tau, and its guards
            xt, g, _ = self.flow.probe(x0, tau)
            self._probe_g = g
            return xt.copy()

        return G.locate(advance, lambda xt: self._probe_g, x0, h0, viol, self.thr, self.mode.act)

    def handle(self, t: float, x: np.ndarray, guards: np.ndarray) -> np.ndarray:
        """Reset at an event: a fall ends the rollout; impacts for arrivals,
        then a consistent mode; the event is recorded."""
        viol = G.violated(guards, self.thr)
        fall = G.fall_reason(viol)
        if fall is not None:
            raise _End(Status.FELL, f"{fall} at t = {t:.3f} s")
        arrivals = [i for i in viol if G.is_arrival(i, self.mode.act)]
        x_in = x.copy() if self.trace is not None else None
        if arrivals and self.samp is not None:  # the sampled controller's switches latch the arrivals
            latch = SAMP.index("latch")
            self.samp[latch] = float(int(self.samp[latch]) | sum(1 << i for i in arrivals if i < 6))
        if arrivals:
            x, ratio = reset.apply_impacts(self.biped, self.mode, x, arrivals, self.slope, model=self.flow.model(x),
                                           friction=True)
            if not self.impact_ratio >= ratio:  # NaN-safe running maximum
                self.impact_ratio = ratio if math.isfinite(ratio) else self.impact_ratio
            self.n_impacts += 1
        else:
            x = x.copy()
        if not np.isfinite(x).all():
            raise _End(Status.DIVERGED, f"non-finite state after the impact at t = {t:.4f} s")
        old = self.mode
        mode = self.select(x, t)
        kind, detail = reset.event_kind(old, mode, arrivals)
        if self.trace is not None:
            self.trace["events"].append({"t": t, "n": self.n, "located": self._located, "p_old": self.flow.p.copy(),
                                         "variant_old": self.flow.variant, "old": old, "new": mode,
                                         "arrivals": list(arrivals), "x_in": x_in, "x_out": x.copy()})
            self._located = None
        self.set_mode(mode, x)
        # guards the new mode violates from the start (no consistent mode
        # existed) stay disarmed until they recover: hysteresis, not chatter
        # (the selection evaluated them in this mode at x, with the same p)
        g = self._selected_guards
        self.armed = g >= -self.thr
        self.events.append(Event(t, kind, detail, x[:9].copy(), x[9:].copy()))
        return x

    def record(self, t: float, x: np.ndarray, aux: np.ndarray) -> None:
        """A sample: t, x (18,) or z (NZ,: with the work integrals), aux."""
        n = self.n
        if n >= self.n_max:
            self._grow()
        self.T[n], self.AUXS[n], self.ACT[n], self.FWD[n] = t, aux, self.mode.act, self.mode.fwd
        self.Z[n, :len(x)] = x
        self.n = n + 1

    def _arming(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(armed (NG,) 0/1, thresholds (NG,)) of the adaptive loop at a mode's
        entry, guards g there. As `handle`'s arming, except that the gap of a
        free constraint that starts within touch_gap below its surface (the
        drift of a just-released held contact: larger with adaptive steps than
        with 2 ms RK4) stays armed, relative to where it starts: moving
        further into the surface is an arrival."""
        armed = g >= -self.thr
        thr = self.thr.copy()
        drift = (~armed[_CONTACT]) & (g[_CONTACT] >= -self.opt.touch_gap) & (_FREE_BITS & ~self.mode.act != 0)
        if drift.any():
            idx = np.flatnonzero(drift) + _CONTACT.start
            thr[idx] -= g[idx]
            armed[idx] = True
        return armed.astype(float), thr

    # the adaptive loop (compiled steps between events) ----------------------
    def _loop_adaptive(self) -> None:
        opt, flow, duration = self.opt, self.flow, self.duration
        x, t = self.x0, 0.0
        start = window(duration)[0]
        bps = sorted({b for b in self.breakpoints if 0 < b < duration} | ({start} if 0 < start < duration else set()))
        bps.append(duration)
        bi = 0
        self.set_push(0.0)
        recent: list[float] = []
        self.set_mode(self.select(x, 0.0), x)
        armed, thr = self._arming(flow.evaluate_current(x)[0])
        z = np.zeros(NZ)
        z[:NX] = x
        h = min(opt.hmax, 1e-3)
        fresh = True
        inconsistent_time = 0.0
        spaces: dict = {}  # id(driver) -> this rollout's Workspace of it
        while True:
            self.checkpoint(t)
            while bps[bi] <= t + 1e-12 and bi < len(bps) - 1:
                bi += 1
                self.set_push(t)
                fresh = True
            if t >= duration - 1e-12 and not fresh:
                break
            if self.n_max - self.n < 2:
                self._grow()
            drv = flow.driver()
            ws = spaces.get(id(drv))
            if ws is None:  # the options, once per driver and rollout
                ws = spaces[id(drv)] = drv.workspace()
                ws.io.rtol, ws.io.atol, ws.io.hmax = opt.rtol, opt.atol, opt.hmax
                ws.io.hmin, ws.io.vmax, ws.io.wtol = 1e-10, 1e3, opt.wtol
                ws.io.atol_rate = opt.atol if opt.atol_rate is None else opt.atol_rate
            io = ws.io
            io.t, io.h, io.t_stop = t, h, bps[bi]
            io.nmax = min(self.n_max - self.n, 512)
            io.fresh = io.record_start = int(fresh)
            io.entry_inconsistent = int(self.entry_inconsistent)
            io.inconsistent_time = inconsistent_time
            io.act = self.mode.act
            io.accepted = 0
            if self.samp is not None:  # the sampled controller: its loop over the samples runs in C
                code = ws.run_sampled(z, flow.p, thr, armed, self.T, self.Z, self.AUXS, self.n, self.samp)
            else:
                code = ws.run(z, flow.p, thr, armed, self.T, self.Z, self.AUXS, self.n)
            k = io.n
            self.ACT[self.n:self.n + k] = self.mode.act
            self.FWD[self.n:self.n + k] = self.mode.fwd
            self.n += k
            self.accepted += io.accepted
            t, h = io.t, io.h
            inconsistent_time = io.inconsistent_time
            self.inconsistent_time = inconsistent_time
            fresh = False
            if code in (Code.STOP, Code.FULL):
                continue
            if code == Code.DIVERGED:
                raise _End(Status.DIVERGED, f"state diverged at t = {t:.3f} s")
            if code == Code.STEP_TOO_SMALL:
                raise _End(Status.DIVERGED, f"step size below 1e-10 s at t = {t:.4f} s (no finite solution)")
            if code != Code.EVENT:
                raise RuntimeError(f"walktune's compiled driver failed (code {int(code)}) at t = {t:.4f} s")
            ev = ws.ev
            t = io.t_event
            first = io.fired
            ze = ev[:NZ].copy()
            ge = ev[NZ:NZ + GUARDS.size].copy()
            ge[first] = min(ge[first], -2 * self.thr[first])  # the guard that fired
            if opt.record_events:
                self.record(t, ze, ev[NZ + GUARDS.size:])  # the state before the reset, at the event
            x = self.handle(t, ze[:NX], ge)
            armed, thr = self._arming(self._selected_guards)
            z = ze
            z[:NX] = x
            fresh = True
            self._count_event(t, recent)

    def _count_event(self, t: float, recent: list[float]) -> None:
        """Chattering: too many events in all, or within the chatter window before t (s)."""
        opt = self.opt
        recent.append(t)
        if len(self.events) > opt.max_events:
            raise _End(Status.CHATTERING, f"more than {opt.max_events} events by t = {t:.3f} s")
        while recent and recent[0] < t - opt.chatter_window:
            recent.pop(0)
        if len(recent) > opt.chatter_events:
            raise _End(Status.CHATTERING, f"{len(recent)} events within {opt.chatter_window} s at t = {t:.3f} s")

    # the loop ---------------------------------------------------------------
    def _loop(self) -> None:
        opt, flow, duration = self.opt, self.flow, self.duration
        x, t = self.x0, 0.0
        bps = [b for b in self.breakpoints if b > 0] + [duration]
        bi = 0
        self.set_push(0.0)
        recent: list[float] = []
        self.set_mode(self.select(x, 0.0), x)
        if self.trace is not None:
            self.trace.update(p0=flow.p.copy(), variant0=flow.variant, mode0=self.mode)
        self.armed = flow.evaluate_current(x)[0] >= -self.thr
        prev = None
        M = MULTI
        T, X, AUXS, ACT, FWD = self.T, self.X, self.AUXS, self.ACT, self.FWD
        while t < duration - 1e-12:
            self.checkpoint(t)
            while bps[bi] <= t + 1e-12:
                bi += 1
                self.set_push(t)
            g = None
            n = self.n
            if opt.multi_step and self.armed.all() and t + M * opt.dt <= bps[bi] + 1e-12 and n + M < self.n_max:
                # fast path: MULTI steps in one call, accepted up to the first
                # step whose start state violates a guard
                xs, Gs, AX = flow.multi(x, opt.dt)
                bad = (Gs < -self.thr[:, None]).any(axis=0)
                j = int(np.argmax(bad)) if bad.any() else M
                if j > 0:
                    tj = t
                    for i in range(j):  # the same sums as single steps
                        T[n + i] = tj
                        tj += opt.dt
                    X[n] = x
                    X[n + 1:n + j] = xs[:, :j - 1].T
                    AUXS[n:n + j] = AX[:, :j].T
                    ACT[n:n + j] = self.mode.act
                    FWD[n:n + j] = self.mode.fwd
                    self.n = n = n + j
                    xj = xs[:, j - 1]
                    if not (np.abs(xj[9:]).max() <= 1e3 and math.isfinite(xj.sum())):  # NaN fails both
                        raise _End(Status.DIVERGED, f"state diverged at t = {t + j * opt.dt:.3f} s")
                    prev = (X[n - 1].copy(), T[n - 1], opt.dt)
                    x = xj.copy()
                    t = tj
                if j == M:
                    continue
                g = Gs[:, j].copy()
            if g is None:
                h = min(opt.dt, bps[bi] - t)
                xn, g, aux = flow.step(x, h)
                g = g.copy()
            viol = g < -self.thr
            if viol.any() and not (viol & self.armed).any():
                # only guards disarmed at a mode's entry (by drift within the
                # contact tolerances, or because no consistent mode existed)
                if self.entry_inconsistent:
                    self.inconsistent_time += h
                viol[:] = False
            if not self.armed.all():
                self.armed |= g >= 0.0
            if viol.any():
                if prev is not None:
                    x0, t0, h0 = prev
                    tau, xe, first = self.locate(x0, h0, G.violated(g, self.thr, self.armed))
                    t = t0 + tau
                    self._located = (t0, tau, first)
                    ge, aux_e = flow.evaluate_current(xe)
                    ge = ge.copy()
                    ge[first] = min(ge[first], -2 * self.thr[first])  # the guard that fired
                    x = xe
                    if opt.record_events and self.n < self.n_max:
                        self.record(t, x, aux_e)  # the state before the reset, at the event
                    # the samples after t0 are dropped: the event is before them
                else:
                    ge = g.copy()
                x = self.handle(t, x, ge)
                self._count_event(t, recent)
                prev = None
                continue
            if n >= self.n_max:
                raise _End(Status.BUDGET, f"step budget ({self.n_max} steps) exhausted at t = {t:.3f} s")
            self.record(t, x, aux)
            if not (np.abs(xn[9:]).max() <= 1e3 and math.isfinite(xn.sum())):
                raise _End(Status.DIVERGED, f"state diverged at t = {t:.3f} s")
            prev = (x, t, h)
            x = xn.copy()
            t += h
        # the final state
        g, aux = flow.evaluate_current(x)
        self.record(t, x, aux)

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
            self._loop_adaptive() if self.adaptive else self._loop()
        except _End as end:
            ended = (end.status, end.reason)
        if self.adaptive:
            self.flow.request_special()
        if self.trace is not None and _traces is not None:
            self.trace["ended"] = ended
            _traces.append(self.trace)
        n = self.n
        T, X, AUXS, ACT, FWD = self.T[:n], self.X[:n], self.AUXS[:n], self.ACT[:n], self.FWD[:n]
        keys, inv = np.unique(ACT * 4 + FWD, return_inverse=True)
        table = np.array([[leg_state(int(k) >> 2, 0, int(k) & 3), leg_state(int(k) >> 2, 1, int(k) & 3)]
                          for k in keys], dtype=np.int8).reshape(-1, 2)
        legs = table[inv.ravel()]
        events = tuple(self.events)
        measured = measure(self.biped, t=T, q=X[:, :9], active=ACT, events=events, aux=AUXS,
                           duration=self.duration, slope=self._direction(),
                           work=self.Z[:n, NX:] if self.adaptive else None, friction=self.friction)
        status, reason = decide_status(ended, measured=measured["measured"],
                                       strike_times=[e.t for e in events if e.kind == "strike"],
                                       window_end=window(self.duration)[1], speed=measured.get("speed", math.nan))
        t_end = float(T[-1]) if n else 0.0
        metrics = metrics_of(measured, status=status, reason=reason, actuation=self.actuation, t_end=t_end,
                             impacts=self.n_impacts, inconsistent_modes=self.inconsistent, events=len(events),
                             wall_time=time.perf_counter() - self.wall0, inconsistent_time=self.inconsistent_time,
                             dt=t_end / self.accepted if self.adaptive and self.accepted else self.opt.dt,
                             terrain=self._terrain_spec(), max_impact_friction_ratio=self.impact_ratio,
                             friction=self.friction)
        return RolloutResult(
            status=status, reason=reason, t_end=t_end, actuation=Actuation(self.actuation),
            t=T, q=X[:, :9], qdot=X[:, 9:], u=AUX.get(AUXS.T, "u").T, active=ACT, leg_states=legs,
            events=events, metrics=metrics, forces=AUX.get(AUXS.T, "lam").T,
            slip=AUX.get(AUXS.T, "slip").T, friction_force=AUX.get(AUXS.T, "f_t").T,
            slip_velocity=AUX.get(AUXS.T, "v_t").T,
        )


def _state_arg(name: str, value, *, default_zero: bool = False) -> np.ndarray:
    """A (9,) finite float array from argument `name`, or a ValueError naming it."""
    if value is None and default_zero:
        return np.zeros(9)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected an array of shape (9,) of floats, got {type(value).__name__}") from None
    if arr.shape != (9,):
        raise ValueError(f"{name}: expected shape (9,), got {arr.shape}")
    if not np.isfinite(arr).all():
        bad = [int(i) for i in np.flatnonzero(~np.isfinite(arr))]
        raise ValueError(f"{name}: expected finite values, got {arr[bad[0]]} at index {bad[0]}")
    return arr


def simulate(biped, gains, q0, *, qdot0=None, duration: float = 10.0, slope: float = 0.0,
             actuation: Actuation | str = Actuation.JOINTS, pushes=(), controller_model: ControllerModel | None = None,
             dt: float | None = None, options: SimOptions | None = None,
             touching=None, terrain: Terrain | None = None, friction: float = math.inf,
             robot: RobotProfile | str | None = None, seed: int | None = None) -> RolloutResult:
    """Roll out the biped under the paper's controller.

    biped: `walktune.Biped`; gains: `walktune.Gains` (anything with
    `vector(state_r, state_l) -> (19,)`); q0: (9,) initial configuration
    (model.md's order; it is shifted along the ground normal so that its
    lowest contact point touches the ground: `walktune.sim.initial`);
    qdot0: (9,) or None (rest); duration: s; slope: ground slope, rad,
    positive uphill; actuation: `Actuation.JOINTS` (Q_u = E u, u of eq. (15), ground
    cannot pull, Filippov equivalent control where the contact set has no
    consistent solution) or `Actuation.IDEAL` (Q_d drives the model
    directly; the value 'joints' or 'ideal' is accepted, another one is a
    ValueError naming the choices); pushes:
    `Push` windows of external force on the torso CoM; controller_model:
    the model eq. (15) uses (default: the plant's own; in `ideal` the plant
    then receives Q_d + E (u_model - u_exact), the torque error of the wrong
    model, with the ideal mode's contact handling); dt: RK4 step (s;
    default `SimOptions.dt`, 2 ms; halved down to `min_dt` if the rollout
    diverges).
    touching: names of the contact points that touch the ground at the
    start (default: the four foot points). terrain: the ground
    (`walktune.ground.Terrain`, e.g. `parse_terrain("rough:sigma=0.01,corr=0.3,seed=1")`;
    default: the line of `slope`); steps with a nonzero slope are measured
    from the sloped line (heights along its normal, positions along it);
    another terrain beside a nonzero slope is a ValueError (a slope is the
    terrain `slope:DEG`). friction: the Coulomb coefficient mu of the feet
    (math.inf, the default: a held point never slips, today's kernels; a
    finite mu: a foot whose force would leave the cone |F_t| <= mu F_n
    slips, with the friction force -mu s F_n, `walktune.plant.friction`; the
    impacts of eq. (5) stay plastic and without slip, their cone ratio is
    `Metrics.max_impact_friction_ratio`); mu <= 0 or NaN is a ValueError.
    robot: a `walktune.robot.RobotProfile` (or a packaged name / YAML path;
    default: 'paper', today's world): the actuators' torque limits,
    torque-speed limits, rotor inertia, joint friction and motor losses act
    in `joints` (a profile with any of them in `ideal` is a ConfigError);
    seed: the seed of the sensor noise (a profile with noisy sensors needs
    one; unused otherwise). Arguments after q0 are
    keyword-only. q0 and qdot0 must have shape (9,) and finite values (a
    ValueError names the argument, the expected and the received shape).
    Returns a `RolloutResult` (status, trajectory, events, typed `Metrics`).
    """
    try:
        actuation = Actuation(actuation)
    except ValueError:
        raise ValueError(f"actuation = {actuation!r}: expected one of {', '.join(a.value for a in Actuation)}") from None
    opt = options or SimOptions()
    if dt is not None:
        opt = dataclasses.replace(opt, dt=float(dt), integrator=Integrator.RK4)
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"duration = {duration!r}: expected a positive number of seconds")
    if not (opt.dt > 0 and math.isfinite(opt.dt)):
        raise ValueError(f"dt = {opt.dt!r}: expected a positive number of seconds")
    problem = run_length_problem(float(duration), opt.dt if opt.integrator is Integrator.RK4 else None)
    if problem is not None:  # the buffers are sized from duration / dt: refused before allocating them
        raise ValueError(problem)
    profile = None if robot is None else load_robot(robot)
    if profile is not None:
        profile.check_actuation(actuation.value)
        if profile.is_paper:
            profile = None  # the paper's world: today's kernels' inputs exactly
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0):
        raise ValueError(f"seed = {seed!r}: expected a whole number >= 0")
    q0 = _state_arg("q0", q0)
    qd0 = _state_arg("qdot0", qdot0, default_zero=True)
    if isinstance(friction, bool) or not (isinstance(friction, (int, float, np.floating)) and friction > 0):
        raise ValueError(f"friction = {friction!r}: expected a friction coefficient > 0 (math.inf: no slip)")
    if terrain is not None:
        if not isinstance(terrain, Terrain):
            raise ValueError(f"terrain = {terrain!r}: expected a walktune.ground.Terrain (parse_terrain(spec))")
        if slope and terrain.kind not in ("flat", "steps"):
            raise ValueError(f"slope = {slope!r} with terrain {terrain.spec!r}: give the slope as the terrain slope:DEG")
        if terrain.kind == "slope":
            slope = terrain.line_angle
    q0 = settle_on_ground(biped, q0, touching or ("toe_r", "heel_r", "toe_l", "heel_l"), slope, terrain=terrain)
    while True:
        sim = _Rollout(biped, gains, actuation=actuation, slope=float(slope), pushes=tuple(pushes),
                       controller_model=controller_model, options=opt, duration=float(duration), x0=np.r_[q0, qd0],
                       terrain=terrain, robot=profile, seed=0 if seed is None else int(seed),
                       friction=float(friction))
        res = sim.run()
        if res.status != Status.DIVERGED or opt.integrator is not Integrator.RK4 or opt.dt / 2 < opt.min_dt * (1 - 1e-9):
            return res
        log.debug("diverged at dt = %g s (%s); again at dt = %g s", opt.dt, res.reason, opt.dt / 2)
        opt = dataclasses.replace(opt, dt=opt.dt / 2)
