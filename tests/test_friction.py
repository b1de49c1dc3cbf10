"""Coulomb friction cones with slip (walktune.plant.friction, walktune.sim.friction).

Checked against closed forms (a block on a slope: it stays put below
atan(mu), slides above it with g (sin a - mu cos a), stops where its speed
reaches zero), against the no-slip plant (a coefficient so large that
nothing slips gives today's rollout), and on recorded biped rollouts (the
ground's force never leaves the cone, friction never does positive work).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from _energy import energy_balance
from _friction_kkt import check_eq7_with_friction_columns, kkt_case

import walktune as wt
from walktune.cli import main
from walktune.plant.mode import Mode
from walktune.sim.friction import SLIP_VEL_TOL
from walktune.sim.guards import THR_FORCE
from walktune.testing.block import Block

G = 9.81


@pytest.fixture(scope="module")
def biped():
    return wt.Biped.default()


@pytest.mark.parametrize("deg", [5.0, 20.0, 26.5])
def test_block_stays_put_below_atan_mu(deg):
    """tan(a) <= mu: the block sticks, the ground's force |F_t| / F_n = tan(a) <= mu, and nothing moves."""
    mu = 0.5
    assert math.tan(math.radians(deg)) < mu
    run = Block(slope=math.radians(deg), mu=mu).run(duration=0.5)
    assert run.events == [] and not run.slip.any()
    assert np.abs(run.x - run.x[0]).max() < 1e-12 and np.abs(run.v).max() < 1e-12
    assert run.f_t / run.f_n == pytest.approx(math.tan(math.radians(deg)) * np.ones(len(run.t)), rel=1e-9)


@pytest.mark.parametrize("deg", [26.7, 30.0, 40.0])
def test_block_slides_above_atan_mu_with_the_coulomb_acceleration(deg):
    """tan(a) > mu: the block slides down from the start with a = g (sin a - mu cos a),
    its friction force on the cone, F_t = mu F_n, against the motion."""
    mu, a = 0.5, math.radians(deg)
    run = Block(slope=a, mu=mu).run(duration=0.5)
    acc = G * (math.sin(a) - mu * math.cos(a))
    assert run.slip[0] == -1 and (run.slip == -1).all()
    assert run.v[-1] == pytest.approx(-acc * run.t[-1], rel=1e-9)
    assert run.x[-1] - run.x[0] == pytest.approx(-0.5 * acc * run.t[-1] ** 2, rel=1e-9)
    assert run.f_t == pytest.approx(mu * run.f_n, rel=1e-9)
    assert run.f_n == pytest.approx(10.0 * G * math.cos(a) * np.ones(len(run.t)), rel=1e-9)


def test_block_sticks_again_where_its_slip_velocity_reaches_zero():
    """Started sliding down at 1 m/s below atan(mu): it decelerates at g (mu cos a - sin a)
    and sticks (a slip -> stick event) at v = 0, t = v0 / that, after v0^2 / (2 that)."""
    mu, a, v0 = 0.5, math.radians(10.0), 1.0
    run = Block(slope=a, mu=mu).run(duration=0.6, v0=-v0)
    dec = G * (mu * math.cos(a) - math.sin(a))
    assert len(run.events) == 1 and run.events[0][1] == "stick"
    assert run.events[0][0] == pytest.approx(v0 / dec, abs=1e-8)
    assert run.x[-1] - run.x[0] == pytest.approx(-v0 ** 2 / (2 * dec), abs=1e-8)
    after = run.t > run.events[0][0]
    assert not run.slip[after].any() and np.abs(run.v[after]).max() < 1e-8


@pytest.fixture(scope="module", params=[("tuned_efficient", "joints"), ("table2", "ideal")])
def rollout_mu06(biped, request):
    name, actuation = request.param
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path(name))
    return wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=10.0, actuation=actuation,
                       friction=0.6)


def _feet(res, biped):
    """Per sample and foot: F_n (its held points' normal forces), F_t, v_t, slip, and 'loaded'."""
    act = res.active
    for foot in (0, 1):
        fn = sum(np.where(act >> (2 * foot + k) & 1, res.forces[:, 2 * foot + k], 0.0) for k in (0, 1))
        on = (act >> 2 * foot & 0b11) > 0
        yield foot, fn, res.friction_force[:, foot], res.slip_velocity[:, foot], res.slip[:, foot], on


def test_the_friction_force_never_leaves_the_cone(rollout_mu06, biped):
    """On recorded rollouts with mu = 0.6 (tuned_efficient in joints, Table II in ideal, 10 s):
    no inconsistent contact mode in Table II (tuned_efficient has one since the impacts slide: a
    least-violation selection, 3.5e-4, of the controller's zero-force constraints right after a
    grazing toe strike that slides at 0.16 m/s; docs/ground.md), and at every sample
    a foot's |F_t| <= mu F_n (to the stick -> slip guard's event threshold, THR_FORCE: the
    event sample lies just past the crossing), a slipping foot's force on the cone and
    against its slip."""
    res = rollout_mu06
    assert res.status == "walking" and (res.actuation != "ideal" or res.metrics.inconsistent_modes == 0)
    assert res.slip.any()  # it does slip (the start)
    for foot, fn, ft, vt, sl, on in _feet(res, biped):
        assert (np.abs(ft[on]) <= 0.6 * fn[on] + 2 * THR_FORCE).all()
        s = sl != 0
        assert np.allclose(ft[s], -0.6 * sl[s] * fn[s], rtol=1e-12, atol=1e-9)
        assert (sl[s] * vt[s] >= -SLIP_VEL_TOL).all()
    assert res.metrics.max_friction_ratio <= 0.6 + 1e-7


def test_friction_work_is_never_positive(rollout_mu06, biped):
    """The friction power F_t v_t of every slipping foot is <= 0 at every sample where it
    moves (to the event thresholds: a lift-off's event sample has F_n = -THR_FORCE), and
    within mu F_n SLIP_VEL_TOL where it is at rest (|v_t| <= SLIP_VEL_TOL: a slip that
    starts on the cone's boundary inherits the stuck foot's Baumgarte acceleration for a
    moment); the metric's friction work is the (negative) trapezoid of it, with a slip
    distance."""
    res = rollout_mu06
    work = 0.0
    for foot, fn, ft, vt, sl, on in _feet(res, biped):
        s = sl != 0
        tol = 0.6 * (2 * THR_FORCE * np.abs(vt[s]) + SLIP_VEL_TOL * np.abs(fn[s])) + 1e-12
        assert (ft[s] * vt[s] <= tol).all()
        moving = s & (np.abs(vt) > SLIP_VEL_TOL)
        assert (ft[moving] * vt[moving] <= 0.6 * 2 * THR_FORCE * np.abs(vt[moving])).all()
        same = (sl[1:] != 0) & (sl[1:] == sl[:-1])
        p = ft * vt
        work += float(np.sum(same * np.diff(res.t) * 0.5 * (p[1:] + p[:-1])))
    m = res.metrics
    assert m.friction_work < 0 and m.friction_work == pytest.approx(work, rel=1e-12)
    assert sum(m.slip_distance) > 0 and m.friction == 0.6


@pytest.mark.parametrize("act", [0b0011, 0b0110, 0b1111, 0b010010])
def test_eq7_with_friction_columns_solves_its_kkt_system(act):
    """wt_plant_fric against the equations it solves: M qdd = Q - h - G + B^T lambda and
    C qdd = b on the held rows (B: a slipping point's normal row J_n - mu s J_t, C: the
    rows without the slipping feet's no-slip rows), the released rows' multipliers 0;
    with no foot slipping, the no-slip eq. (7) of walktune.plant.acceleration (Cholesky)."""
    from walktune.plant.acceleration import acceleration_function, row_flags
    from walktune.plant.friction import friction_acceleration_function

    F, F0 = friction_acceleration_function(), acceleration_function()
    case = kkt_case(act)
    M, hG, A, b, Q = case
    f = np.asarray(row_flags(np.array([act >> i & 1 for i in range(6)], float))).ravel()
    mu = 0.7
    for slip in ((0, 0), (1, 0), (0, -1), (-1, 1)):
        qdd, lam, dlam = (np.asarray(v) for v in F(M, hG, A, b, f, Q, mu, np.array(slip, float)))
        qdd, lam = qdd.ravel(), lam.ravel()
        held = check_eq7_with_friction_columns(case, f, slip, mu, qdd, lam, dlam,
                                               lambda Q2, s=slip: F(M, hG, A, b, f, Q2, mu, np.array(s, float))[1])
        assert np.abs(lam[~held]).max(initial=0.0) < 1e-12
        if slip == (0, 0):
            qdd0, lam0, _ = (np.asarray(v).ravel() for v in F0(M, hG, A, b, f, Q))
            assert qdd == pytest.approx(qdd0, abs=1e-10) and lam == pytest.approx(lam0, abs=1e-10)


def test_infinite_friction_keeps_todays_kernels_and_metrics(biped):
    """friction = inf (the default) runs the no-slip variants: no slip, no friction work."""
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path("tuned_efficient"))
    res = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=1.0, actuation="joints")
    assert not res.slip.any() and not res.friction_force.any()
    m = res.metrics
    assert m.friction == math.inf and m.friction_work == 0.0 and m.slip_distance == (0.0, 0.0)


def test_the_mode_carries_the_slip_signs_beside_its_flags():
    m = Mode(0b0111, 0, 0b11)
    s = m.with_slip((1, -1))
    assert s != m and s.flags().tolist() == m.flags().tolist()
    assert s.slip_signs().tolist() == [1.0, -1.0] and m.slip_signs().tolist() == [0.0, 0.0]


@pytest.mark.parametrize("bad", [0.0, -0.5, math.nan, True])
def test_a_bad_friction_coefficient_is_a_value_error(biped, bad):
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path("tuned_efficient"))
    with pytest.raises(ValueError, match="friction = "):
        wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=0.1, friction=bad)


@pytest.mark.parametrize("bad", ["0", "-1", "nan", "lots"])
def test_a_bad_friction_option_is_one_line_and_exit_2(capsys, bad):
    assert main(["simulate", "--friction", bad, "--duration", "0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"friction = {bad}" in err[0]


def test_stability_exact_with_a_finite_friction_is_refused(capsys):
    assert main(["stability", "--friction", "0.8", "--method", "exact"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--friction 0.8" in err[0] and "--method fd" in err[0]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "spec"), [("tuned_efficient", "flat"), ("tuned_efficient", "slope:-3"),
                                            ("v0.60", "rough:sigma=0.003,corr=0.3,seed=2")])
def test_energy_closes_with_friction_losses(biped, name, spec):
    """mu = 0.4, in joints: over the window [5, 10] s the actuators' net
    work of eq. (15) (the integrated work integrals) = the change of mechanical energy +
    the kinetic energy lost in the impacts of eq. (5) + the work the slipping feet's
    friction dissipates (Metrics.friction_loss, > 0 here), within 1 % of the net work.
    The impact losses include what the feet's friction takes in sliding impacts.
    (On rough ground at mu = 0.4 with sliding impacts tuned_efficient, v0.81, v1.00 and v1.10
    fall on seeds 1 and 2; v0.60 walks there, slipping 0.54 J away in the window on seed 2.)"""
    from walktune.ground import parse_terrain

    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path(name))
    res = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=10.0, actuation="joints",
                      terrain=parse_terrain(spec), friction=0.4)
    assert res.status == "walking"
    e, loss = energy_balance(biped, res, t0=5.0, t1=10.0), res.metrics.friction_loss
    assert e.impact_loss > 0 and loss > 0.5
    assert abs(e.work - e.change - e.impact_loss - loss) < 0.01 * abs(e.work)


def test_the_mode_selection_evaluates_slip_signs_only_until_one_is_consistent(biped, monkeypatch):
    """select_mode tries the feet's slip signs one at a time: at every event of a slipping rollout it picks what
    evaluating every option first (the brute force below) picks, with fewer evaluations."""
    from walktune.sim import reset
    from walktune.sim.friction import friction_violation, slip_options
    from walktune.sim.modes import candidate_modes, violation

    def brute_force(evaluate, x, cand, fwd, *, sliding, max_sliding, prefer, resolution, friction):
        best, best_v, best_g = None, math.inf, None
        for base in candidate_modes(cand, sliding=sliding, max_sliding=max_sliding + 1, prefer=prefer, fwd=fwd):
            g, aux = evaluate(x, base)
            if not math.isfinite(aux.sum()):
                continue
            stuck = aux
            tries = [(m, g, aux) if m == base else (m, *evaluate(x, m)) for m in slip_options(base, aux)]
            for mode, gm, am in tries:
                if not math.isfinite(am.sum()):
                    continue
                v = violation(mode, cand, am, resolution) + friction_violation(mode, am, friction, stuck)
                if v == 0.0 and mode.slide.bit_count() <= max_sliding:
                    return mode, True, 0.0, gm
                if v < best_v:
                    best, best_v, best_g = mode, v, gm
        return best, best is not None and best_v == 0.0, best_v, best_g

    lazy = reset.select_mode
    calls = {"lazy": 0, "brute": 0, "events": 0}

    def counted(evaluate, key):
        def ev(x, mode):
            calls[key] += 1
            return evaluate(x, mode)
        return ev

    def both(evaluate, x, *args, **kwargs):
        want = brute_force(counted(evaluate, "brute"), x, *args, **kwargs)
        got = lazy(counted(evaluate, "lazy"), x, *args, **kwargs)
        assert (got.mode, got.consistent, got.violation) == want[:3]
        assert np.array_equal(got.guards, want[3])
        calls["events"] += 1
        return got

    monkeypatch.setattr(reset, "select_mode", both)
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path("tuned_efficient"))
    res = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=3.0, friction=0.4)
    assert sum(res.metrics.slip_distance) > 0.05 and calls["events"] > 20
    assert calls["lazy"] < calls["brute"]
