"""Rebounds below the event location's resolution (`walktune.sim.rebound`) and the event that needs them:
the sampled controller's tuned_efficient gait from fig4 at 1 kHz, where a left toe strike and the left
knee's stop arrive together at zero gap (docs/robot.md, "Convergence with the defaults").

Checked against independent computations: the flight's top against the sampled parabola; eq. (5) with
bilateral rows and the impacts at the event against every active set of the impact's KKT system, on the
biped's own model (numpy / CasADi, not the simulator's kernels); the mode after the event against every held
set of the candidates, each judged by its forces and gap accelerations as the module docstring of
`walktune.sim.modes` states them."""
import dataclasses
import itertools

import numpy as np
import pytest

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.contact.constraints import active_rows
from walktune.contact.impact import impact
from walktune.controller.leg_state import knee_locked
from walktune.model.symbolic import CONSTRAINTS
from walktune.plant.layout import AUX
from walktune.plant.mode import Mode
from walktune.robot import Sampling, load_robot
from walktune.sim import events as EV
from walktune.sim import reset
from walktune.sim.guards import THR_GAP
from walktune.sim.modes import ACC_TOL
from walktune.sim.rebound import REBOUND_HEIGHT, rebounds

TOE_L, KNEE_L = 2, 5


def _top_sampled(g0, v, a):
    """The highest gap of the flight g0 + v t + a t^2 / 2 (a < 0) until it is back at g0, on 20001 instants."""
    t = np.linspace(0.0, 2 * v / -a, 20001)
    return float((g0 + v * t + 0.5 * a * t * t).max())


def test_a_rebound_is_a_flight_that_stays_within_the_event_threshold():
    rng = np.random.default_rng(5)
    seen = {True: 0, False: 0}
    for _ in range(400):
        g0 = rng.uniform(-2e-9, 1e-9)
        a = -10 ** rng.uniform(0, 4)
        v = 10 ** rng.uniform(-6, -2)
        top = _top_sampled(g0, v, a)
        if abs(top - REBOUND_HEIGHT) < 1e-3 * REBOUND_HEIGHT:
            continue  # (the sampled top's own error, 6e-10 relative at most, is far below this margin)
        gap, rate, gdd = np.zeros(6), np.zeros(6), np.zeros(6)
        gap[TOE_L], rate[TOE_L], gdd[TOE_L] = g0, v, a
        inside = top <= REBOUND_HEIGHT
        assert rebounds(gap, rate, gdd, among=1 << TOE_L, depth=3e-9) == (inside << TOE_L), (g0, v, a, top)
        assert rebounds(gap, rate, gdd, among=1 << 3, depth=3e-9) == 0  # (only the constraints it is given)
        seen[inside] += 1
    assert min(seen.values()) > 50
    # separating away from a pull-less mode, approaching, or deeper than the depth: never a rebound
    gap, rate, gdd = np.zeros(6), np.full(6, 1e-4), np.full(6, -1e3)
    gdd[0], rate[1], gap[2] = 0.0, -1e-4, -4e-9
    assert rebounds(gap, rate, gdd, among=0b000111, depth=3e-9) == 0


def _kkt_impact(M, A, v, uni, eq):
    """Eq. (5) by brute force: every subset K of the unilateral rows `uni` held at rate 0 with the
    equality rows `eq`, solved as the KKT system of the least kinetic-metric change; the solutions whose
    impulses on K are >= 0 and whose released rows do not approach. Returns [(K, v+, impulses of K + eq)]."""
    out = []
    for r in range(len(uni) + 1):
        for K in itertools.combinations(uni, r):
            rows = list(K) + list(eq)
            n = len(rows)
            kkt = np.block([[M, -A[rows].T], [A[rows], np.zeros((n, n))]])
            try:
                sol = np.linalg.solve(kkt, np.r_[np.zeros(9), -A[rows] @ v])
            except np.linalg.LinAlgError:
                continue
            vp, lam = v + sol[:9], sol[9:]
            if (lam[:len(K)] >= -1e-9).all() and all(A[i] @ vp >= -1e-10 for i in uni if i not in K):
                out.append((K, vp, lam))
    return out


def test_bilateral_rows_give_eq5_with_those_rows_held_as_equalities(biped):
    rng = np.random.default_rng(2)
    q0 = wt.initial_state("fig4", biped)
    for _ in range(60):
        q = q0 + rng.normal(size=9) * 0.05
        qd = rng.normal(size=9)
        # (at most one point per foot: a foot's four rows are dependent, and so the brute force's multipliers)
        names = [rng.choice(["toe_r", "heel_r"]), rng.choice(["toe_l", "heel_l"]), "knee_r", "knee_l"]
        names = [c for c in names if rng.random() < 0.7] or ["toe_l", "knee_l"]
        both = [c for c in names if rng.random() < 0.5] or names[:1]
        M = biped.mass_matrix(q)
        A, _ = biped.constraint_rows(q, qd, 0.0)
        uni, slip = active_rows([c for c in names if c not in both])
        eq = slip + active_rows(both)[1] + active_rows(both)[0]
        uni = [i for i in uni if i not in active_rows(both)[0]]
        ref = _kkt_impact(M, A, qd, uni, eq)
        assert len(ref) >= 1
        v = impact(biped, q, qd, names, 0.0, bilateral=both)
        assert np.allclose(v, ref[0][1], atol=1e-8, rtol=1e-8), (names, both)
        assert np.abs(A[active_rows(both)[0]] @ v).max() < 1e-9  # the bilateral rows end at rate 0
    # without bilateral rows: the same doubles as before (the same code path)
    q, qd = q0 + 0.01, np.linspace(-1, 1, 9)
    assert np.array_equal(impact(biped, q, qd, ["toe_l", "knee_l"], 0.0),
                          impact(biped, q, qd, ["toe_l", "knee_l"], 0.0, bilateral=()))


def _sampled_1khz(biped, *, duration):
    """tuned_efficient from fig4 under the paper's actuators, the controller sampled at 1 kHz with the default
    switches (periodic samples only: no contact trigger), as `bench/robot_sampling.py` runs it."""
    robot = dataclasses.replace(load_robot("paper"), name="1000 Hz", sampling=Sampling(rate=1000.0))
    gains = wt.Gains.from_yaml(resolve_gains_path("tuned_efficient"))
    return wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=duration, robot=robot)


def _consistent_held_sets(sw, x, cand, fwd):
    """Every held subset of `cand` whose mode (no sliding: the sampled controller) is consistent at x, by
    brute force: held foot points and unlocked held knees push (force >= 0), free candidates do not
    accelerate into their surface (gap acceleration >= -ACC_TOL)."""
    ok = []
    idx = [i for i in range(6) if cand >> i & 1]
    for r in range(len(idx) + 1):
        for sub in itertools.combinations(idx, r):
            act = sum(1 << i for i in sub)
            _, aux = sw.flow.evaluate(x, Mode(act, 0, fwd))
            if not np.isfinite(aux).all():
                continue
            lam, gdd = AUX.get(aux, "lam"), AUX.get(aux, "gdd")
            push = all(lam[i] >= 0 for i in sub if i < 4) and all(
                lam[8 + i - 4] >= 0 for i in sub if i >= 4 and not knee_locked(act, i - 4, fwd))
            free = all(gdd[i] >= -ACC_TOL for i in idx if i not in sub)
            if push and free:
                ok.append(act)
    return ok


def test_the_toe_and_the_knee_stop_arriving_at_zero_gap_are_held_together(biped, monkeypatch):
    """At 2.36304 s the left knee's stop releases the left toe (at gap ~1e-16 m), the toe strikes again and
    its plastic impact releases the knee: both rebounds below the event threshold. The mode after that
    re-strike holds both, consistently; the rollout walks on."""
    seen = []
    arrive, mode_after = EV.Switching._arrive, EV.Switching._mode_after

    def spy_arrive(self, x, arrivals, t):
        x_in = x.copy()
        out = arrive(self, x, arrivals, t)
        if 2.36303 < t < 2.36305 and arrivals == [TOE_L] and self.mode.act >> KNEE_L & 1:
            q = x_in[:9] if out[1] is None else out[1][0]
            seen.append({"t": t, "old": self.mode, "q": q.copy(), "v_minus": x_in[9:].copy(),
                         "x_plain": out[0].copy()})
        return out

    def spy_mode_after(self, x, t, arrivals):
        x_out, mode = mode_after(self, x, t, arrivals)
        if seen and seen[-1]["t"] == t:
            geo = self.flow.geometry(x_out)
            cand = reset.candidates(AUX.get(geo, "gap"), AUX.get(geo, "gap_rate"), touch_gap=self.opt.touch_gap,
                                    touch_vel=self.opt.touch_vel)
            _, aux_plain = self.flow.evaluate(x, mode_plain := self._selection(x, t)[0].mode)
            seen[-1].update(x_out=x_out.copy(), mode=mode, cand=cand, held=self.held_rebounds,
                            ok=_consistent_held_sets(self, x_out, cand, mode.fwd),
                            mode_plain=mode_plain, gdd_plain=AUX.get(aux_plain, "gdd").copy())
        return x_out, mode

    monkeypatch.setattr(EV.Switching, "_arrive", spy_arrive)
    monkeypatch.setattr(EV.Switching, "_mode_after", spy_mode_after)
    r = _sampled_1khz(biped, duration=3.0)
    assert r.status == "walking" and r.t_end == pytest.approx(3.0)
    assert len(seen) == 1, [e["t"] for e in seen]
    ev = seen[0]
    old = ev["old"]
    assert old.act == 0b110010  # heel_r, knee_r, knee_l held; the toe arrives

    # eq. (5) at the re-strike by brute force on the biped's own model: its one solution releases the knee
    q, v = ev["q"], ev["v_minus"]
    M, (A, _) = biped.mass_matrix(q), biped.constraint_rows(q, v, 0.0)
    names = [CONSTRAINTS[i] for i in range(6) if old.act >> i & 1 or i == TOE_L]
    locked = [CONSTRAINTS[4 + leg] for leg in (0, 1) if knee_locked(old.act, leg, old.fwd)]
    uni, slip = active_rows([c for c in names if c not in locked])
    eq = slip + [8 + ("knee_r", "knee_l").index(k) for k in locked]
    sols = _kkt_impact(M, A, v, uni, eq)
    assert len(sols) == 1 and 9 not in sols[0][0]  # the knee_l stop row (ROWS 9) released
    v_plain = sols[0][1]
    assert np.allclose(v_plain, ev["x_plain"][9:], atol=1e-9)  # the simulator's plain impact: the same
    rate_knee, gdd_knee = A[9] @ v_plain, ev["gdd_plain"][KNEE_L]
    assert 1e-4 < rate_knee < 1e-3 and gdd_knee < -100  # separating faster than touch_vel, pulled back hard
    assert rate_knee ** 2 / (-2 * gdd_knee) < THR_GAP  # its flight's top: below the event threshold
    assert not ev["mode_plain"].act >> KNEE_L & 1  # the plain selection frees the knee: it would strike again

    # the mended reset holds both; the same configuration, the toe and the knee at rest on their surfaces
    mode = ev["mode"]
    assert mode.act >> TOE_L & 1 and mode.act >> KNEE_L & 1 and ev["held"] >= 1
    x_out = ev["x_out"]
    assert np.array_equal(x_out[:9], q)
    A_out, _ = biped.constraint_rows(q, x_out[9:], 0.0)
    assert abs(A_out[2] @ x_out[9:]) < 1e-9 and abs(A_out[9] @ x_out[9:]) < 1e-9
    # ... and the mode is consistent: among every held set's, the largest consistent one (the preference order)
    assert mode.act in ev["ok"]
    assert max(ev["ok"], key=lambda m: m.bit_count()).bit_count() == mode.act.bit_count()


def test_the_sampled_1khz_gait_walks_10_s_near_the_continuous_speed(biped):
    r = _sampled_1khz(biped, duration=10.0)
    gains = wt.Gains.from_yaml(resolve_gains_path("tuned_efficient"))
    cont = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=10.0)  # (the continuous controller)
    assert r.status == "walking" and r.t_end == pytest.approx(10.0), r.reason
    assert cont.status == "walking"
    assert abs(r.metrics.speed / cont.metrics.speed - 1) < 0.01


def test_a_single_rebound_strikes_again_as_an_ordinary_impact(biped, monkeypatch):
    """Table II from fig5 under human_scale sampled at 1 kHz (a case of bench/identity.py): the right heel's
    touchdown at 64.557 ms releases the left toe and the right knee's stop as rebounds below the event
    threshold; the toe strikes again 3.3 us later and that impact releases no rebound, so nothing is held:
    the re-strike stays an event of its own, as before the rebounds were held."""
    calls = []
    hold = EV.Switching._hold_rebounds

    def spy(self, x, t, sel, cand, arrivals):
        before, n = self._released, self.held_rebounds
        out = hold(self, x, t, sel, cand, arrivals)
        calls.append((t, list(arrivals), before, self._released, self.held_rebounds - n))
        return out

    monkeypatch.setattr(EV.Switching, "_hold_rebounds", spy)
    human = load_robot("human_scale")
    r = wt.simulate(biped, wt.Gains.from_yaml(resolve_gains_path("table2")), wt.initial_state("fig5", biped),
                    duration=0.07, robot=dataclasses.replace(human, sampling=Sampling(rate=1000.0)))
    touch = [c for c in calls if 0.06455 < c[0] < 0.06456 and c[1] == [1]]  # heel_r arrives
    assert len(touch) == 1 and touch[0][3] == (1 << TOE_L | 1 << 4)  # the left toe and the right knee noted
    again = calls[calls.index(touch[0]) + 1]
    assert again[1] == [TOE_L] and 0 < again[0] - touch[0][0] < 1e-5  # the toe's re-strike, microseconds on
    assert again[2] == touch[0][3] and again[3] == 0 and again[4] == 0  # it releases none: nothing held
    assert sum(c[4] for c in calls) == 0
    assert any(e.kind == "strike" and e.detail == "toe_l" and e.t == again[0] for e in r.events)
