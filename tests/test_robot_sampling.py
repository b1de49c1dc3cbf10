"""The sampled controller in the compiled driver (walktune.sim.sampled, driver_sampled.c, WT_HELD): a zero-order
hold of the torques, a sensing delay, seeded sensor noise, eq. (13)'s QP per sample; checked on the
recorded trajectory against the controller rebuilt independently (CasADi's virtual machine for the terms
of eqs. (13)-(15) at the recorded states, numpy's brute-force active sets for the QP, scipy's NNLS for its
multipliers)."""
from __future__ import annotations

import dataclasses
import math
from itertools import combinations

import casadi as ca
import numpy as np
import pytest

import walktune as wt
from walktune.codegen.functions import plant_of
from walktune.config import resolve_gains_path
from walktune.errors import ConfigError
from walktune.plant.layout import FORCE_ROWS, NX, P
from walktune.robot import Sampling, Sensors, load_robot
from walktune.sim.flow import Flow

RATE = 500.0  # Hz
DURATION = 0.3  # s: the first strides' contact changes, before any chatter


@pytest.fixture(scope="module")
def gains():
    return wt.Gains.from_yaml(resolve_gains_path("tuned_efficient"))


def _robot(rate=RATE, delay=0.0, **sensors):
    """The periodic samples only (no contact trigger), exact switches."""
    return dataclasses.replace(load_robot("paper"), name="sampled",
                               sampling=Sampling(rate=rate, delay=delay, contact_trigger=math.inf),
                               sensors=Sensors(contact_gap=0.0, **sensors))


#: N: the least normal force of eq. (13)'s QP on a sensed foot point (the profile's default at 500 Hz and
#: 1 kHz, the rates below: min_force, 10 N, under min_force_rate / rate)
MIN_FORCE = Sampling().least_force(1000.0)
assert MIN_FORCE == Sampling().least_force(RATE)


def _run(biped, gains, robot, seed=None, duration=DURATION):
    return wt.simulate(biped, gains, wt.initial_state("fig4"), duration=duration, robot=robot, seed=seed)


def _changes(r):
    """Indices i where the applied torques change between samples i and i + 1."""
    return np.flatnonzero(np.abs(np.diff(r.u, axis=0)).max(axis=1) > 0)


def test_torques_are_held_between_sample_instants(biped, gains):
    r = _run(biped, gains, _robot())
    period = 1 / RATE
    changes = _changes(r)
    assert len(changes) > 0.5 * DURATION * RATE  # nearly every sample changes them
    for i in changes:  # a sample instant k T in [t_i, t_(i+1)]: the only place the torques change
        k = np.ceil(r.t[i] / period - 1e-9)
        assert k * period <= r.t[i + 1] + 1e-12, (r.t[i], r.t[i + 1])


def _terms(biped, gains, robot=None):
    """The controller's terms (u of eq. (15), H, r, lam0, L, watch) at a state and contact set, by the SX
    function the C driver was generated from (evaluated in CasADi's virtual machine, not the compiled code);
    with a robot profile, under its actuators (the rotors in M)."""
    x, p = ca.SX.sym("x", NX), ca.SX.sym("p", P.size)
    fn = ca.Function("ctrl", [x, p], list(plant_of(biped).controller_qp(x, p)))
    flow = Flow(biped, gains, actuation="joints", slope=0.0, baumgarte=100.0, h_min=0.8, blend_states=True,
                err=None, sliding="qp", actuators=None if robot is None else robot.kernel_entries(),
                sampled=robot is not None)

    def terms(xs, act):
        p0 = flow.p.copy()
        P.put(p0, "act", [act >> i & 1 for i in range(6)])
        u, H, r, lam0, L, watch = (np.asarray(v) for v in fn(xs, p0))
        return u.ravel(), H, r.ravel(), lam0.ravel(), L, watch.ravel() > 0.5
    return terms


def _qp13_brute_force(H, r, lam0, L, watch, fmin):
    """Eq. (13) with a ground that cannot pull, min 1/2 u^T H u - r^T u subject to lam0 + L u >= lo on the
    watched rows (lo: fmin on the foot points, 0 on the stops), by brute force: the full KKT system of
    every subset of the watched rows taken as binding, the feasible one of least objective (numpy's
    dense solve, independent of the driver's Schur complements). (u, binding rows)."""
    lo = np.where(np.arange(6) < 4, fmin, 0.0)
    rows = np.flatnonzero(watch)
    best = None
    for k in range(len(rows) + 1):
        for Z in combinations(rows, k):
            Z = list(Z)
            K = np.block([[H, -L[Z].T], [L[Z], np.zeros((k, k))]])
            try:
                sol = np.linalg.solve(K, np.r_[r, lo[Z] - lam0[Z]])
            except np.linalg.LinAlgError:
                continue
            u, nu = sol[:6], sol[6:]
            lam = lam0 + L @ u
            if (nu >= -1e-7).all() and (lam[rows] >= lo[rows] - 1e-7).all():
                obj = 0.5 * u @ H @ u - r @ u
                if best is None or obj < best[0] - 1e-9:
                    best = (obj, u, Z)
    assert best is not None
    return best[1], best[2]


def _controller(biped, gains, fmin=MIN_FORCE, robot=None):
    """The sampled controller at a state and sensed contact set, rebuilt from its definition: eq. (13)'s QP
    over the set (brute force), a contact held at the least force released where eq. (15) without it
    needs a pull there, the QP again over what is left (its terms computed afresh: the driver reuses the
    release test's). (u, the contact set used, the binding rows)."""
    terms = _terms(biped, gains, robot)

    def ctrl(xs, act):
        for _ in range(7):
            u15, H, r, lam0, L, watch = terms(xs, act)
            u, Z = _qp13_brute_force(H, r, lam0, L, watch, fmin)
            released = [j for j in Z if lam0[j] + L[j] @ terms(xs, act & ~(1 << j))[0] < 0]
            if not released:
                return u, act, Z
            act &= ~sum(1 << j for j in released)
        raise AssertionError("more releases than contacts")
    return ctrl


@pytest.mark.parametrize("delay", [0.0, 0.003])
def test_the_applied_torques_are_the_controller_at_the_state_sensed_delay_earlier(biped, gains, delay):
    """Over [k T + d, (k+1) T + d) the joints get u of eq. (15) at the state sampled at k T: a delay d
    shifts the controller's response by d (d = 0 and d = 1.5 T)."""
    r = _run(biped, gains, _robot(delay=delay))
    ctrl = _controller(biped, gains)
    period = 1 / RATE
    event_times = np.array([e.t for e in r.events])
    checked = 0
    for k in range(1, int((DURATION - delay) * RATE) - 1):
        ts = k * period
        if np.any((event_times > ts - period - 1e-9) & (event_times <= ts + 1e-9)):
            continue  # a contact arrived since the last sample: the latched switch (not modelled here)
        i = int(np.argmin(np.abs(r.t - ts)))
        assert abs(r.t[i] - ts) < 1e-12
        expect = ctrl(np.r_[r.q[i], r.qdot[i]], int(r.active[i]))[0]
        j = int(np.searchsorted(r.t, ts + delay + 1e-12))  # the first sample after the torques arrived
        if j >= len(r.t) or r.t[j] > ts + delay + period + 1e-12:
            continue
        assert np.allclose(r.u[j], expect, rtol=1e-9, atol=1e-7), (k, r.u[j], expect)
        checked += 1
    assert checked > 0.5 * DURATION * RATE
    if delay:  # before the first delayed torques arrive, the initial state's are held
        first = _changes(r)[0]
        assert r.t[first + 1] > delay - 1e-12


def test_the_torques_satisfy_the_kkt_conditions_of_eq13_with_a_ground_that_cannot_pull(biped, gains):
    """At every sample the applied torques u solve eq. (13) over the contact set the controller used: the
    contact forces lam0 + L u >= lo on the watched rows (the ground cannot pull: lo = MIN_FORCE on a
    foot point, 0 at a stop), H u - r = L_Z^T nu with nu >= 0 (scipy's NNLS on the rows at their bound:
    complementarity), and u is eq. (15)'s own where no row binds; the force model lam0 + L u is the
    plant's eq. (7) force (its compiled kernel, recorded) under the torques held there. The heel strikes of tuned_efficient's
    first strides bind (the ground would have to pull under eq. (15)) and some contacts are released."""
    from scipy.optimize import nnls

    rate, duration = 1000.0, 0.4
    r = _run(biped, gains, _robot(rate=rate), duration=duration)
    ctrl, terms = _controller(biped, gains), _terms(biped, gains)
    lo = np.where(np.arange(6) < 4, MIN_FORCE, 0.0)
    event_times = np.array([e.t for e in r.events])
    binding = released = checked = same = 0
    for k in range(1, int(duration * rate) - 1):
        ts = k / rate
        if np.any((event_times > ts - 1 / rate - 1e-9) & (event_times <= ts + 1e-9)):
            continue  # a latched arrival since the last sample
        i = int(np.argmin(np.abs(r.t - ts)))
        j = int(np.searchsorted(r.t, ts + 1e-12))
        if abs(r.t[i] - ts) > 1e-12 or j >= len(r.t) or r.t[j] > ts + 1 / rate + 1e-12:
            continue
        xs, u = np.r_[r.q[i], r.qdot[i]], r.u[j]
        _, used, _ = ctrl(xs, int(r.active[i]))
        u15, H, rr, lam0, L, watch = terms(xs, used)
        lam = lam0 + L @ u
        assert (lam[watch] >= lo[watch] - 1e-6).all(), (ts, lam, watch)
        at_bound = watch & (lam < lo + 1e-6)
        if not at_bound.any():
            assert np.allclose(u, u15, rtol=1e-12, atol=1e-9), (ts, u, u15)
        else:
            nu, res = nnls(L[at_bound].T, H @ u - rr)
            assert res < 1e-6 * max(1.0, np.abs(rr).max()), (ts, res)
            binding += 1
        released += used != int(r.active[i])
        if used == int(r.active[i]):  # the QP's force model against the plant's eq. (7) (the compiled kernel)
            plant = r.forces[i][list(FORCE_ROWS)]  # at k T, under the torques held before the sample
            model = lam0 + L @ r.u[i]
            assert np.allclose(model[watch], plant[watch], rtol=1e-6, atol=1e-3), (ts, model, plant)
            same += 1
        checked += 1
    assert checked > 0.5 * duration * rate and same > 0.5 * checked
    assert binding > 0.1 * checked, (binding, released, checked)


@pytest.mark.parametrize("trigger", [math.inf, 0.0])
def test_the_same_seed_repeats_bit_for_bit_and_two_seeds_differ(biped, gains, trigger):
    noisy = _robot(rate=1000.0, angle_noise=1e-3, rate_noise=1e-2, imu_angle_noise=1e-3, encoder_resolution=1e-4)
    noisy = dataclasses.replace(noisy, sampling=dataclasses.replace(noisy.sampling, contact_trigger=trigger))
    a, b, c = (_run(biped, gains, noisy, seed=s, duration=0.2) for s in (1, 1, 2))
    assert np.array_equal(a.t, b.t) and np.array_equal(a.q, b.q) and np.array_equal(a.u, b.u)
    assert not np.array_equal(a.u[: min(len(a.u), len(c.u))], c.u[: min(len(a.u), len(c.u))])


def test_a_sampled_profile_is_refused_where_it_cannot_run(biped, gains):
    with pytest.raises(ConfigError, match="actuation = 'ideal'"):
        wt.simulate(biped, gains, wt.initial_state("fig4"), duration=0.1, actuation="ideal", robot=_robot())
    with pytest.raises(ConfigError, match="adaptive integrator"):
        wt.simulate(biped, gains, wt.initial_state("fig4"), duration=0.1, dt=1e-3, robot=_robot())
    noisy_continuous = dataclasses.replace(load_robot("paper"), sensors=Sensors(angle_noise=1e-3))
    with pytest.raises(ConfigError, match="finite sampling.rate"):
        wt.simulate(biped, gains, wt.initial_state("fig4"), duration=0.1, robot=noisy_continuous)


#: the constraint names of the events' details, CONSTRAINTS order (bit i)
_NAMES = ("toe_r", "heel_r", "toe_l", "heel_l", "knee_r", "knee_l")


def _arrival_bits(event):
    """The bits of the constraints an event's impact landed (strike, touchdown, knee_stop), else 0."""
    if event.kind not in ("strike", "touchdown", "knee_stop"):
        return 0
    return sum(1 << _NAMES.index(name) for name in event.detail.split(","))


def _triggered(rate=RATE, latency=0.0, **sampling):
    """A profile whose contact events trigger a sample `latency` s after them, with exact switches."""
    return dataclasses.replace(load_robot("paper"), name="triggered",
                               sampling=Sampling(rate=rate, contact_trigger=latency, **sampling),
                               sensors=Sensors(contact_gap=0.0, release_rate=0.0))


def test_a_contact_event_triggers_a_sample_at_once(biped, gains):
    """With contact_trigger 0 the torques after every event that changes the plant's held set or lands a
    point are the controller (rebuilt independently) at the state after the reset, for the held set and
    the landed points, not the torques held from the last periodic sample; an event that changes
    neither (a sliding set's 'mode') keeps the held torques."""
    r = _run(biped, gains, _triggered())
    ctrl = _controller(biped, gains)
    period = 1 / RATE
    checked = kept = 0
    for e in r.events:
        at = np.flatnonzero(np.abs(r.t - e.t) < 1e-12)
        if abs(e.t / period - round(e.t / period)) < 1e-6 or len(at) < 2:
            continue  # at a periodic instant: not the trigger's doing
        same_t = [f for f in r.events if abs(f.t - e.t) < 1e-12]
        if e is not same_t[-1]:
            continue  # the last of several events at one instant: after all of them
        i, before = at[-1], at[0]
        arrived = sum(_arrival_bits(f) for f in same_t)
        if arrived == 0 and int(r.active[i]) == int(r.active[before]):
            assert np.array_equal(r.u[i], r.u[before]), (e, r.u[i], r.u[before])
            kept += 1
            continue
        expect = ctrl(np.r_[r.q[i], r.qdot[i]], int(r.active[i]) | arrived)[0]
        assert np.allclose(r.u[i], expect, rtol=1e-9, atol=1e-7), (e, r.u[i], expect)
        assert not np.allclose(r.u[i], r.u[before]), e  # the torques changed at the event
        checked += 1
    assert checked >= 4, checked


def test_a_triggered_sample_waits_its_latency(biped, gains):
    """With contact_trigger d the torques change d after the last of a run of contact events (each event
    re-arms the trigger; all between two periodic samples) to the controller at the state there (the
    landed points' switches latched), and not at the events themselves."""
    latency = 0.3e-3  # s: 0.15 T
    r = _run(biped, gains, _triggered(latency=latency))
    ctrl = _controller(biped, gains)
    period = 1 / RATE
    checked = 0
    for e in r.events:
        ts = e.t + latency
        last = np.floor(e.t / period + 1e-9) * period  # the last periodic sample at or before the event
        run = [f for f in r.events if last + 1e-12 < f.t <= ts + 1e-12]
        if ts >= last + period - 1e-9 or run[-1] is not e or e.t - run[0].t >= latency:
            continue  # a periodic sample comes first, a later event re-arms the trigger, or an earlier fired
        if not any(_arrival_bits(f) or f.kind == "liftoff" for f in run):
            continue
        i = int(np.argmin(np.abs(r.t - ts)))
        assert abs(r.t[i] - ts) < 1e-12, (e, r.t[i], ts)  # a step ends at the triggered sample
        for f in run:  # held across the events themselves
            at = np.flatnonzero(np.abs(r.t - f.t) < 1e-12)
            assert np.array_equal(r.u[at[-1]], r.u[at[0]]), f
        j = int(np.searchsorted(r.t, ts + 1e-12))
        assert np.array_equal(r.u[i], r.u[int(np.searchsorted(r.t, last + 1e-12))])  # until the trigger
        expect = ctrl(np.r_[r.q[i], r.qdot[i]], int(r.active[i]) | sum(_arrival_bits(f) for f in run))[0]
        assert np.allclose(r.u[j], expect, rtol=1e-9, atol=1e-7), (e, r.u[j], expect)
        checked += 1
    assert checked >= 2, checked


def _state_error(biped, gains, robot, reference, duration):
    r = _run(biped, gains, robot, duration=duration)
    assert r.t[-1] == reference.t[-1]
    return np.abs(np.r_[r.q[-1], r.qdot[-1]] - np.r_[reference.q[-1], reference.qdot[-1]]).max()


def test_the_sampled_controller_converges_at_first_order(biped, gains):
    """tuned_efficient's first 0.1 s from fig4 (a heel strike that throws the other foot's toe off at
    2 mm/s, the toe's return, a knee stop, a toe strike), paper's actuators: the state at 0.1 s against
    the continuous controller's. With a contact event triggering a sample at once (contact_trigger 0), a
    switch kept on by its 1 mm gap reading off once its point leaves faster than min(1 cm/s, 10 m/s^2 /
    rate) (release_accel; or as soon as it leaves, release_rate 0) and a least force min(10 N,
    1e4 N/s / rate), the error falls tenfold from 10 kHz to 100 kHz (a zero-order hold: first order);
    the defaults (periodic samples only, a 1 cm/s release rate, 10 N at every rate) do not converge: the
    thrown-off toe's switch stays on, the controller keeps it in its contact set."""
    duration = 0.1
    reference = _run(biped, gains, None, duration=duration)
    paper = load_robot("paper")

    default = dataclasses.replace(paper, name="default", sampling=Sampling(rate=1e5))
    e_default = _state_error(biped, gains, default, reference, duration)
    for sensors in (Sensors(release_accel=10.0), Sensors(release_rate=0.0)):
        def converging(rate):
            return dataclasses.replace(paper, name="s", sensors=sensors,
                                       sampling=Sampling(rate=rate, min_force_rate=1e4, contact_trigger=0.0))
        e4, e5 = (_state_error(biped, gains, converging(rate), reference, duration) for rate in (1e4, 1e5))
        assert e5 < 0.2 * e4 and e5 < 1e-3, (sensors, e4, e5)
        assert e_default > 50 * e5, (e_default, e5)


def test_a_triggered_samples_torques_reach_the_joints_a_delay_later(biped, gains):
    """With contact_trigger 0 and a sensing delay d, the torques sensed at a contact event (the state
    after its reset, the held set and the landed points) reach the joints at the event's time + d, like a
    periodic sample's; they are not applied at the event itself."""
    delay = 0.003  # s: 1.5 T
    r = _run(biped, gains, dataclasses.replace(_triggered(), sampling=Sampling(rate=RATE, delay=delay,
                                                                                contact_trigger=0.0)))
    ctrl = _controller(biped, gains)
    period = 1 / RATE
    times = np.array([e.t for e in r.events])
    checked = 0
    for e in r.events:
        same_t = [f for f in r.events if abs(f.t - e.t) < 1e-12]
        arrived = sum(_arrival_bits(f) for f in same_t)
        if e is not same_t[-1] or not arrived or abs(e.t / period - round(e.t / period)) < 1e-6:
            continue
        ta = e.t + delay
        if ta + period > r.t[-1]:
            continue  # past the window's end
        if np.any(np.abs((ta / period) - np.round(ta / period)) < 1e-6) or \
                np.any((times > e.t + 1e-12) & (times < ta + period)):
            continue  # a periodic arrival at the same instant, or another event before the next one
        at = np.flatnonzero(np.abs(r.t - e.t) < 1e-12)
        assert np.array_equal(r.u[at[-1]], r.u[at[0]]), e  # not at the event
        i = int(np.argmin(np.abs(r.t - ta)))
        assert abs(r.t[i] - ta) < 1e-12, (e, r.t[i], ta)  # a step ends where they arrive
        j = int(np.searchsorted(r.t, ta + 1e-12))
        expect = ctrl(np.r_[r.q[at[-1]], r.qdot[at[-1]]], int(r.active[at[-1]]) | arrived)[0]
        assert np.allclose(r.u[j], expect, rtol=1e-9, atol=1e-7), (e, r.u[j], expect)
        checked += 1
    assert checked >= 2, checked


def test_a_released_contacts_next_pass_is_the_controller_over_what_is_left(biped):
    """human_scale at 1 kHz stands (docs/robot.md) with a contact the QP holds at its least force and the
    release test lets go at each sample: the driver's next pass over what is left takes the terms that
    release test computed. Its applied torques against the controller rebuilt (the terms afresh in CasADi's
    virtual machine, the QP by brute force) over 40 samples of the stance, each with a release."""
    robot = dataclasses.replace(load_robot("human_scale"), sampling=Sampling(rate=1000.0))
    gains = wt.Gains.from_yaml(resolve_gains_path("table2"))
    r = wt.simulate(biped, gains, wt.initial_state("fig5", biped), duration=1.0, robot=robot)
    ctrl = _controller(biped, gains, fmin=robot.sampling.least_force(1000.0), robot=robot)
    event_times = np.array([e.t for e in r.events])
    checked = 0
    for k in range(960, 1000):
        ts = k / 1000.0
        if np.any((event_times > ts - 1e-3 - 1e-9) & (event_times <= ts + 1e-9)):
            continue  # a latched arrival since the last sample
        i = int(np.argmin(np.abs(r.t - ts)))
        j = int(np.searchsorted(r.t, ts + 1e-12))
        assert abs(r.t[i] - ts) < 1e-12 and r.t[j] <= ts + 1e-3 + 1e-12
        u, used, _ = ctrl(np.r_[r.q[i], r.qdot[i]], int(r.active[i]))
        assert used != int(r.active[i]), ts  # a contact released at this sample
        assert np.allclose(r.u[j], u, rtol=1e-9, atol=1e-7), (ts, r.u[j], u)
        checked += 1
    assert checked > 30
