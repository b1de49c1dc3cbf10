"""The discrete side of a rollout: its contact mode, the guards' thresholds
and arming, the resets at its events, and their record.

At an event the compiled driver has located (`walktune.sim.adaptive`), a
`Switching` applies the reset (`Switching.handle`, one named step each): a
fall ends the rollout; the sampled controller latches the arrivals; the
arriving foot points the location left just below the ground moved onto it
(`walktune.sim.surface`), then the arrivals' plastic impacts of eq. (5)
(`walktune.sim.reset.apply_impacts`; with friction, sliding impacts); then a
consistent mode for the state after them (`walktune.sim.reset.select_mode`),
where the re-strike of a rebound below the event threshold releases another,
the rebounds held (`walktune.sim.rebound`),
or where friction leaves none, a tangential impact (`walktune.sim.tangential`);
then the new mode is entered and the event recorded. It arms the guards for
the new mode (`arming`: one rule for both integrators) and counts the events
against the chattering budget.
"""
from __future__ import annotations

import logging
import math
from typing import Any

import numpy as np

from walktune.controller.leg_state import knee_locked
from walktune.model.symbolic import CONSTRAINTS
from walktune.plant.layout import AUX, GUARDS
from walktune.plant.mode import Mode
from walktune.sim import guards as G
from walktune.sim import rebound, reset, surface
from walktune.sim.flow import Flow
from walktune.sim.options import SimOptions
from walktune.sim.result import Event
from walktune.sim.sampled import SAMP
from walktune.sim.status import Ended, Status
from walktune.sim.tangential import tangential_impact

__all__ = ["Switching"]

log = logging.getLogger(__name__)

_CONTACT = GUARDS.slice("contact")
#: bit i of constraint i (CONSTRAINTS order), to test which are free in a mode
_FREE_BITS = np.array([1 << i for i in range(6)])
_THR: dict[int, np.ndarray] = {}


def _thresholds(act: int) -> np.ndarray:
    """`walktune.sim.guards.thresholds` of a held set, cached per held set (read-only: `Switching.arming` copies)."""
    thr = _THR.get(act)
    if thr is None:
        thr = _THR[act] = G.thresholds(act)
        thr.flags.writeable = False
    return thr


class Switching:
    """The mode and events of one rollout of `flow`.

    biped: `walktune.Biped` (its impacts, eq. (5)); slope: rad; options:
    `SimOptions`; sliding: the equivalent control may hold a constraint by
    sliding (`joints` without a sampled controller); drift_gap: m, how far
    below its surface a free gap may start and still be armed (`arming`);
    samp: the sampled controller's state (its switches latch the arrivals)
    or None; trace: the `tracing` dict each event's entry is appended to, or
    None."""

    def __init__(self, flow: Flow, *, biped: Any, slope: float, options: SimOptions, sliding: bool,
                 drift_gap: float,
                 samp: np.ndarray | None, trace: dict[str, Any] | None, friction: float = math.inf):
        self.flow = flow
        self.biped = biped
        self.slope = slope
        self.opt = options
        self.sliding = sliding
        self.drift_gap = drift_gap
        self.samp = samp
        self.trace = trace
        self.friction = friction
        self.mode = Mode(0)
        self.thr = G.thresholds(0)
        self.events: list[Event] = []
        self.n_impacts = 0
        self.impact_ratio = math.nan  # the largest impact friction ratio so far (`reset.impact_friction_ratio`)
        self.inconsistent = 0
        #: impacts with friction that had no consistent outcome (also counted in `inconsistent`)
        self.inconsistent_impacts = 0
        self.entry_inconsistent = False
        #: tangential impacts without collision taken where no mode was consistent (`walktune.sim.tangential`)
        self.tangential_impacts = 0
        #: impacts whose rebounds below the event location's resolution were held (`_hold_rebounds`)
        self.held_rebounds = 0
        #: the rebounds below the event location's resolution the last impact released and did not hold
        self._released = 0
        #: the guards (NG,) the last selection evaluated in its mode at its state
        self.selected_guards = np.zeros(GUARDS.size)
        self._recent: list[float] = []

    def set_mode(self, mode: Mode, x: np.ndarray) -> None:
        self.flow.set_mode(mode, x)
        self.mode = mode
        # a held constraint's guard is its force (N), a free one's its gap (m, rad)
        self.thr = _thresholds(mode.act)

    def select(self, x: np.ndarray, t: float) -> Mode:
        """A consistent mode for x (`walktune.sim.reset.select_mode`); an
        inconsistent one is counted (its violated guards are then disarmed by `arming`)."""
        sel, cand = self._selection(x, t)
        self._book(sel, t, cand)
        assert sel.mode is not None
        return sel.mode

    def _selection(self, x: np.ndarray, t: float) -> tuple[reset.Selection, int]:
        """(`walktune.sim.reset.select_mode`'s selection at x, the candidates' bit mask); a state where
        no mode can be evaluated ends the rollout."""
        opt = self.opt
        geo = self.flow.geometry(x)
        cand = reset.candidates(AUX.get(geo, "gap"), AUX.get(geo, "gap_rate"), touch_gap=opt.touch_gap,
                                touch_vel=opt.touch_vel)
        sel = reset.select_mode(self.flow.trials(x), x, cand, reset.forward_legs(AUX.get(geo, "ahead")),
                                sliding=self.sliding, max_sliding=opt.max_sliding, prefer=opt.prefer,
                                resolution=opt.sliding, friction=self.friction)
        if sel.mode is None:
            raise Ended(Status.DIVERGED, f"no contact mode can be evaluated at t = {t:.4f} s")
        return sel, cand

    def _book(self, sel: reset.Selection, t: float, cand: int) -> None:
        """Record a selection: its consistency (an inconsistent one counted) and its guards."""
        self.entry_inconsistent = not sel.consistent
        if not sel.consistent:
            log.debug("no consistent mode at t=%.5f (cand %s); least violation %.3g", t, cand, sel.violation)
            self.inconsistent += 1
        if sel.guards is not None:
            self.selected_guards = sel.guards

    def _tangential(self, x: np.ndarray, t: float, sel: reset.Selection,
                    cand: int) -> tuple[np.ndarray, reset.Selection]:
        """Where no mode is consistent with Coulomb friction (the Painleve-like case): the tangential
        impact without collision of `walktune.sim.tangential` (eq. (5) with the friction cone on the
        candidates, no arrival: a slipping foot sticks at once), taken
        when a consistent mode exists after it and counted (`tangential_impacts`); else (x, sel) as
        they were (the least-violating mode at x)."""
        model = self.flow.model(x)
        locked = tuple(CONSTRAINTS[4 + leg] for leg in (0, 1) if knee_locked(self.mode.act, leg, self.mode.fwd))
        imp = tangential_impact(x[:9], x[9:], cand, locked=locked, model=model, mu=self.friction, slope=self.slope)
        if imp is None:
            return x, sel
        x_new = np.concatenate((x[:9], imp.qdot))
        after, _ = self._selection(x_new, t)
        if not after.consistent:
            log.debug("a tangential impact at t=%.5f leaves no consistent mode (violation %.3g)", t, after.violation)
            return x, sel
        log.debug("tangential impact at t=%.5f: feet %s stick, kinetic energy %.6g -> %.6g J", t, imp.feet,
                  *imp.energy)
        self.tangential_impacts += 1
        self._note_ratio(reset.impact_friction_ratio(imp.rows, imp.impulses))
        return x_new, after

    def arming(self, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(armed (NG,) 0/1, thresholds (NG,)) at a mode's entry, guards g
        there (both integrators). Guards the mode violates from the start (no
        consistent mode existed) stay disarmed until they recover: hysteresis,
        not chatter. Except that the gap of a free constraint that starts
        within drift_gap below its surface (the drift of a just-released held
        contact) stays armed, relative to where it starts: moving further into
        the surface is an arrival. (The adaptive steps' drift_gap is
        `SimOptions.touch_gap`; fixed steps, which drift less, have 0: they
        keep the arming their rollouts always had, and the push margins of
        the stability analysis with them.)"""
        armed = g >= -self.thr
        thr = self.thr.copy()
        drift = (~armed[_CONTACT]) & (g[_CONTACT] >= -self.drift_gap) & (_FREE_BITS & ~self.mode.act != 0)
        if drift.any():
            idx = np.flatnonzero(drift) + _CONTACT.start
            thr[idx] -= g[idx]
            armed[idx] = True
        return armed.astype(float), thr

    def handle(self, t: float, x: np.ndarray, guards: np.ndarray, *, n: int,
               located: tuple[float, float, int] | None) -> np.ndarray:
        """The reset at an event at t (s), state x (18,), guards there (the
        one that fired below its threshold): a fall ends the rollout;
        impacts for arrivals, then a consistent mode; the event is recorded
        (n: the samples recorded so far; located: (start of the step it was
        located in, s; time into that step, s; the guard that fired) or None:
        `tracing`'s entry). Returns the state after the reset."""
        viol = G.violated(guards, self.thr)
        self._stop_at_fall(viol, t)
        arrivals = [i for i in viol if G.is_arrival(i, self.mode.act)]
        x_in = x.copy() if self.trace is not None else None
        self._latch(arrivals)
        x, projection = self._arrive(x, arrivals, t)
        old = self.mode
        x, mode = self._mode_after(x, t, arrivals)
        if self.trace is not None:
            self._trace_event(t, n=n, located=located, old=old, new=mode, arrivals=arrivals, x_in=x_in, x_out=x,
                              projection=projection)
        self._enter(t, old, mode, arrivals, x)
        return x

    def reselect(self, t: float, x: np.ndarray) -> bool:
        """The mode again at an event's state x (18,) at t (s), under the
        torques the sampled controller's triggered sample computed there
        (`Sampling.contact_trigger` 0: the contact interrupt's torques act
        from the event on, so the mode after the reset must be consistent
        with them, not with the torques held before it). A changed mode is
        recorded as one more event at t (no impact: the state is kept; not
        traced: a sampled controller runs in the adaptive integrator only);
        the selection's guards are booked for `arming` either way. Returns
        whether the mode changed."""
        old, mode = self.mode, self.select(x, t)
        if mode == old:
            return False
        self._enter(t, old, mode, [], x)
        return True

    # the steps of `handle` (and `reselect`), in their order ------------------
    @staticmethod
    def _stop_at_fall(viol: list[int], t: float) -> None:
        """A violated fall guard (torso too low, a knee on the ground) ends the rollout at t (s)."""
        fall = G.fall_reason(viol)
        if fall is not None:
            raise Ended(Status.FELL, f"{fall} at t = {t:.3f} s")

    def _latch(self, arrivals: list[int]) -> None:
        """The sampled controller's switches latch the arriving foot points and knees (none: nothing)."""
        if arrivals and self.samp is not None:
            latch = SAMP.index("latch")
            self.samp[latch] = float(int(self.samp[latch]) | sum(1 << i for i in arrivals if i < 6))

    def _arrive(self, x: np.ndarray, arrivals: list[int],
                t: float) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray] | None]:
        """(the state after the arrivals' impacts, the projection of `_onto_surface` or None): the arriving
        points moved onto the ground, then the plastic impacts of eq. (5) (with a finite mu, eq. (5) with
        the friction cone: sliding impacts; knee stops alike), counted (`_count_impact`); without arrivals
        a copy of x. A non-finite state after them ends the rollout."""
        projection = None
        if arrivals:
            x, model, projection = self._onto_surface(x, arrivals)
            x, ratio, ok = reset.apply_impacts(self.biped, self.mode, x, arrivals, self.slope, model=model,
                                               friction=self.friction)
            self._count_impact(ratio, ok, t)
        else:
            x = x.copy()
        if not np.isfinite(x).all():
            raise Ended(Status.DIVERGED, f"non-finite state after the impact at t = {t:.4f} s")
        return x, projection

    def _count_impact(self, ratio: float, ok: bool, t: float) -> None:
        """Count an impact of eq. (5) at t (s): one without a consistent sticking / sliding outcome (the
        least-violating one was taken) counts as an inconsistent mode would; its friction ratio joins the
        running maximum (`_note_ratio`)."""
        if not ok:
            log.debug("no consistent impact with friction at t=%.5f", t)
            self.inconsistent += 1
            self.inconsistent_impacts += 1
        self._note_ratio(ratio)
        self.n_impacts += 1

    def _note_ratio(self, ratio: float) -> None:
        """An impact's friction ratio |P_t| / P_n (`reset.impact_friction_ratio`) into the running maximum
        `impact_ratio` (NaN-safe: a NaN ratio leaves it, a first finite one starts it)."""
        if not self.impact_ratio >= ratio:
            self.impact_ratio = ratio if math.isfinite(ratio) else self.impact_ratio

    def _mode_after(self, x: np.ndarray, t: float, arrivals: list[int]) -> tuple[np.ndarray, Mode]:
        """(the state, the mode) after the reset at x, t (s): a consistent mode of eq. (7) (its forces in
        the cones, its free gaps not approaching: `_selection`); after the impact of `arrivals`, the
        rebounds it released below the event location's resolution held where a consistent mode holds them
        (`_hold_rebounds`, which moves x when taken); where none is consistent with Coulomb friction, the
        tangential impact of `_tangential` (which moves x when taken); the selection is booked (`_book`)."""
        sel, cand = self._selection(x, t)
        if arrivals and not math.isfinite(self.friction):
            x, sel, cand = self._hold_rebounds(x, t, sel, cand, arrivals)
        else:
            self._released = 0
        if not sel.consistent and math.isfinite(self.friction):  # Painleve-like: a tangential impact
            x, sel = self._tangential(x, t, sel, cand)
        self._book(sel, t, cand)
        assert sel.mode is not None
        return x, sel.mode

    def _hold_rebounds(self, x: np.ndarray, t: float, sel: reset.Selection, cand: int,
                       arrivals: list[int]) -> tuple[np.ndarray, reset.Selection, int]:
        """(x, sel, cand) after the frictionless impact of `arrivals` (x: the state after it, sel, cand: the
        selection there and its candidates). The constraints that impact released (it held them, or they
        arrived) which rebound below the event location's resolution in the selected mode
        (`walktune.sim.rebound.rebounds`) are noted; where an arrival is such a rebound of the event before
        (its re-strike) and this impact releases rebounds in turn (the alternation the event threshold
        feeds, `walktune.sim.rebound`), eq. (5) again with them held (`rebound.hold_rebounds`) and the
        selection at that state, kept when it is consistent and holds them (repeated while the kept
        selection releases more); else (x, sel, cand) as they were."""
        held = self.mode.act | sum(1 << i for i in arrivals if i < 6)
        found = self._rebounds(x, sel, cand, held)
        restrike = any(self._released >> i & 1 for i in arrivals)
        if found and restrike:
            locked = tuple(CONSTRAINTS[4 + leg] for leg in (0, 1) if knee_locked(self.mode.act, leg, self.mode.fwd))
            hold = 0
            for _ in range(6):
                x_new = rebound.hold_rebounds(self.biped, x, held=held, hold=hold | found, locked=locked,
                                              slope=self.slope, model=self.flow.model(x))
                if not np.isfinite(x_new).all():
                    break
                sel_new, cand_new = self._selection(x_new, t)
                if not sel_new.consistent or sel_new.mode is None or (hold | found) & ~sel_new.mode.act:
                    break
                log.debug("t=%.6f: rebounds %s held", t, f"{found:06b}")
                hold |= found
                x, sel, cand = x_new, sel_new, cand_new
                found = self._rebounds(x, sel, cand, held & ~hold)
                if not found:
                    break
            self.held_rebounds += int(hold != 0)
        self._released = found
        return x, sel, cand

    def _rebounds(self, x: np.ndarray, sel: reset.Selection, cand: int, held: int) -> int:
        """`walktune.sim.rebound.rebounds` at the post-impact state x among the constraints of `held` (bit
        mask) that the selection `sel` (candidates `cand`) leaves free and that are not candidates (the
        selected mode's gap accelerations evaluated only where a gap and its rate could qualify)."""
        if sel.mode is None:
            return 0
        among = held & ~sel.mode.act & ~cand
        if not among:
            return 0
        geo = self.flow.geometry(x)
        gap, rate = AUX.get(geo, "gap").tolist(), AUX.get(geo, "gap_rate").tolist()
        if not any(rate[i] > 0.0 and gap[i] <= rebound.REBOUND_HEIGHT for i in range(6) if among >> i & 1):
            return 0
        _, aux = self.flow.evaluate(x, sel.mode)
        return rebound.rebounds(np.asarray(gap), np.asarray(rate), AUX.get(aux, "gdd"), among=among,
                                depth=self.drift_gap + 2 * G.THR_GAP)

    def _trace_event(self, t: float, *, n: int, located: tuple[float, float, int] | None, old: Mode, new: Mode,
                     arrivals: list[int], x_in: np.ndarray | None, x_out: np.ndarray,
                     projection: tuple[np.ndarray, np.ndarray] | None) -> None:
        """`tracing`'s entry of the event (before the new mode is entered: p and the variant are still the
        old mode's)."""
        assert self.trace is not None
        self.trace["events"].append({"t": t, "n": n, "located": located, "p_old": self.flow.p.copy(),
                                     "variant_old": self.flow.variant, "old": old, "new": new,
                                     "arrivals": list(arrivals), "x_in": x_in, "x_out": x_out.copy(),
                                     "projection": projection})

    def _enter(self, t: float, old: Mode, mode: Mode, arrivals: list[int], x: np.ndarray) -> None:
        """Enter `mode` at x, t (s) from `old`: the flow set to it, the event recorded (its kind from the
        arrivals and the modes, `reset.event_kind`) and counted against the chattering budget (`_count`)."""
        kind, detail = reset.event_kind(old, mode, arrivals)
        self.set_mode(mode, x)
        self.events.append(Event(t, kind, detail, x[:9].copy(), x[9:].copy()))
        self._count(t)

    def _onto_surface(self, x: np.ndarray, arrivals: list[int]) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray],
                                                                          tuple[np.ndarray, np.ndarray] | None]:
        """(x, eq. (5)'s (M, A) at it, the projection) with the arriving
        foot points that the event location left below the ground (the
        -THR_GAP threshold, plus a released contact's drift up to
        drift_gap) moved onto it (`walktune.sim.surface`; the projection:
        its (q+, dq+/dq), or None, and x itself, when none is below)."""
        model = self.flow.model(x)
        if all(i >= 4 for i in arrivals):  # knees only
            return x, model, None
        # The gaps are evaluated again here with the variant's generic kernel, not taken from the aux the
        # driver reported at the event (rollout.py's ev): where a mode-specialized library ran (its flags
        # as constants, compiled with -fassociative-math) those differ from the generic kernel's in the
        # last bits (up to 6e-17 m), and the moved q with them: not the same numbers (bench/identity.py
        # --compare: v0.81 on rough ground, seeds 1-3, then differ at round-off, the speed in its 13th
        # digit). On the generic library they are the same numbers.
        proj = surface.onto_surface(x[:9], AUX.get(self.flow.geometry(x), "gap"), *model, held=self.mode.act,
                                    arrivals=arrivals, depth=self.drift_gap + 2 * G.THR_GAP)
        if proj is None:
            return x, model, None
        x = np.concatenate((proj[0], x[9:]))
        return x, self.flow.model(x), proj

    def _count(self, t: float) -> None:
        """Chattering: too many events in all, or within the chatter window before t (s)."""
        opt, recent = self.opt, self._recent
        recent.append(t)
        if len(self.events) > opt.max_events:
            raise Ended(Status.CHATTERING, f"more than {opt.max_events} events by t = {t:.3f} s")
        while recent and recent[0] < t - opt.chatter_window:
            recent.pop(0)
        if len(recent) > opt.chatter_events:
            raise Ended(Status.CHATTERING, f"{len(recent)} events within {opt.chatter_window} s at t = {t:.3f} s")
