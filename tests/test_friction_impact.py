"""Plastic impacts with Coulomb friction (walktune.contact.impact_friction): sliding impacts.

Checked against a closed form (a block landing flat on an inclined plane
sticks when |v_t| <= mu |v_n| and slides out with v_t - mu |v_n| sign(v_t)
otherwise), against a brute-force enumeration of every normal active set
and every foot state (stick, slide +, slide -), each solved as its own KKT
system and checked against Coulomb's impact law, at the biped's heel
strikes with random velocities and coefficients; against Coulomb's law
read off the momentum jump M (v+ - v-) alone; against scipy's minimizer of
Gauss's function with Moreau's friction dissipation; and against eq. (5)
(a large mu gives it exactly).
"""
from __future__ import annotations

import math
from itertools import product

import numpy as np
import pytest

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.contact.constraints import active_rows
from walktune.contact.impact import impact
from walktune.contact.impact_friction import friction_impact
from walktune.controller.leg_state import knee_locked
from walktune.model.symbolic import CONSTRAINTS
from walktune.sim.friction import SLIP_VEL_TOL
from walktune.sim import reset
from walktune.testing.block import Block


@pytest.fixture(scope="module")
def biped():
    return wt.Biped.default()


def _recorded(biped, *, friction, duration, spied):
    """Run Table II in `ideal` from fig4, recording each impact's (mode, x-, arrivals, x+) through the
    reset function `spied` of walktune.sim.reset, and the mode selected right after each."""
    calls, selected = [], []
    real, real_select = getattr(reset, spied), reset.select_mode

    def spy(biped_, mode, x, arrivals, slope, model=None, **kw):
        out = real(biped_, mode, x, arrivals, slope, model, **kw)
        calls.append((mode, x.copy(), list(arrivals), out[0].copy(), len(selected)))
        return out

    def select_spy(*args, **kw):
        sel = real_select(*args, **kw)
        selected.append(sel.mode)
        return sel

    gains = wt.Gains.from_yaml(resolve_gains_path("table2"))
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(reset, spied, spy)
        mp.setattr(reset, "select_mode", select_spy)
        res = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=duration, actuation="ideal",
                          friction=friction)
    return res, [(*c[:4], selected[c[4]]) for c in calls]


@pytest.fixture(scope="module")
def strikes(biped):
    """(q, qd-, names, locked) at the impacts of a 3 s no-slip rollout of Table II in `ideal`."""
    _, calls = _recorded(biped, friction=math.inf, duration=3.0, spied="apply_impacts")
    return [_impact_args(mode, x, arrivals) for mode, x, arrivals, _, _ in calls]


def _impact_args(old, x, arrivals):
    names = [CONSTRAINTS[i] for i in range(6) if old.act >> i & 1 or i in arrivals]
    locked = [CONSTRAINTS[4 + leg] for leg in (0, 1) if knee_locked(old.act, leg, old.fwd)]
    return x[:9].copy(), x[9:].copy(), names, locked


def _rows(names, locked):
    uni, slip = active_rows([a for a in names if a not in locked])
    return uni, slip, [8 + ("knee_r", "knee_l").index(k) for k in locked]


def _foot_pts(uni, f):
    return [i for i in (2 * f, 2 * f + 1) if i in uni]


def _coulomb_violations(A, v, pn, pt, uni, mu, slip, tol_p, tol_v):
    """The conditions of a plastic impact with Coulomb friction that v+ and the impulses break:
    pn: normal (and knee) impulse by unilateral row, pt: each foot's tangential impulse."""
    bad = []
    for u in uni:
        if pn[u] < -tol_p:
            bad.append(f"row {u} pulls ({pn[u]:.3g})")
        if A[u] @ v < -tol_v:
            bad.append(f"row {u} penetrates ({A[u] @ v:.3g})")
        if pn[u] > tol_p and abs(A[u] @ v) > 1e3 * tol_v:
            bad.append(f"row {u} pushes while separating")
    for f in (0, 1):
        pts = _foot_pts(uni, f)
        if not pts:
            continue
        fn = sum(pn[i] for i in pts)
        if abs(pt[f]) > mu * fn + tol_p:
            bad.append(f"foot {f} outside the cone ({pt[f]:.4g} vs {mu * fn:.4g})")
        loaded = [i for i in pts if pn[i] > tol_p]
        if not loaded:
            continue
        vt = float(A[4 + loaded[0]] @ v)
        if abs(vt) > 1e3 * tol_v and abs(pt[f] + mu * np.sign(vt) * fn) > tol_p + 1e-9 * abs(fn):
            bad.append(f"foot {f} slides at {vt:.3g} m/s without the impulse -mu s P_n")
        if slip is not None and slip[f] and -slip[f] * vt > tol_v:
            bad.append(f"foot {f} slides against its sign")
    return bad


def _brute_force(M, A, vm, uni, slip_rows, eq, mu, *, tol_p, tol_v):
    """Every consistent (v+, slip) over all normal active sets and foot states, each solved as the KKT
    system [[M, -B_S^T], [A_S, 0]] [v; P] = [M v-; 0] (B: a sliding point's row J_n - mu s J_t)."""
    feet = [f for f in (0, 1) if _foot_pts(uni, f)]
    found = []
    for c in product(*[(0, 1, -1) if f in feet else (0,) for f in (0, 1)]):
        for mask in range(1 << len(uni)):
            K = [u for j, u in enumerate(uni) if mask >> j & 1]
            S = K + [r for r in slip_rows if not c[(r - 4) // 2]] + eq
            B = np.array([A[r] - mu * c[r // 2] * A[r + 4] if r < 4 and c[r // 2] else A[r] for r in S]).reshape(-1, 9)
            n = len(S)
            kkt = np.block([[M, -B.T], [A[S].reshape(-1, 9), np.zeros((n, n))]])
            rhs = np.r_[M @ vm, np.zeros(n)]
            sol, *_ = np.linalg.lstsq(kkt, rhs, rcond=None)
            if np.abs(kkt @ sol - rhs).max() > 1e-8 * (1 + np.abs(rhs).max()):
                continue
            v, P = sol[:9], dict(zip(S, sol[9:]))
            pn = {u: P.get(u, 0.0) for u in uni}
            pt = [sum(P.get(r, 0.0) for r in slip_rows if (r - 4) // 2 == f) if not c[f]
                  else -mu * c[f] * sum(pn[i] for i in _foot_pts(uni, f)) for f in (0, 1)]
            if not _coulomb_violations(A, v, pn, pt, uni, mu, c, tol_p, tol_v):
                found.append((v, c))
    return found


def _from_momentum(M, A, vm, v, uni, slip_rows, eq):
    """Normal impulses (by row) and each foot's tangential impulse, recovered from M (v+ - v-) alone."""
    rows = uni + slip_rows + eq
    lam, *_ = np.linalg.lstsq(A[rows].T, M @ (v - vm), rcond=None)
    got = dict(zip(rows, lam))
    return {u: got[u] for u in uni}, [sum(got.get(4 + 2 * f + k, 0.0) for k in (0, 1)) for f in (0, 1)]


def _perturbed_impacts(biped, strikes, *, seed):
    """At the first 8 of `strikes`, 4 impacts with friction each: a random mu in [0.1, 2] and v- the
    recorded one plus N(0, 0.3) noise (from `seed`); yields (q, names, locked, M, A, (uni, slip rows,
    locked-knee rows), mu, v-, the impact's `friction_impact` outcome)."""
    rng = np.random.default_rng(seed)
    for q, qd, names, locked in strikes[:8]:
        M = biped.mass_matrix(q)
        A, _ = biped.constraint_rows(q, qd)
        rows = _rows(names, locked)
        for _ in range(4):
            mu = float(rng.uniform(0.1, 2.0))
            vm = qd + rng.normal(scale=0.3, size=9)
            yield q, names, locked, M, A, rows, mu, vm, friction_impact(biped, q, vm, names, locked=locked, mu=mu)


@pytest.mark.parametrize(("vt", "vn", "mu", "deg"), [(0.3, -1.0, 0.5, 0.0), (-0.49, -1.0, 0.5, 10.0),
                                                     (0.8, -1.0, 0.5, 0.0), (-1.5, -0.6, 0.4, -15.0),
                                                     (2.0, -0.5, 1.0, 20.0)])
def test_a_block_landing_flat_sticks_inside_the_cone_and_slides_out_of_it(vt, vn, mu, deg):
    """Closed form of a block landing flat (both corners) with (v_t, v_n) along the plane: P_n = m |v_n|;
    |v_t| <= mu |v_n|: it stops (P_t = -m v_t); else it slides out at v_t - mu |v_n| sign(v_t), P_t = -mu s P_n."""
    blk = Block(slope=math.radians(deg), mu=mu)
    q, M, A = blk.impact_model()
    a = blk.slope
    t, n = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    vm = np.zeros(9)
    vm[:2] = vt * t + vn * n
    out = friction_impact(None, q, vm, ["toe_r", "heel_r"], mu=mu, model=(M, A))
    lam = dict(zip(out.rows, out.impulses))
    m = blk.mass
    sticks = abs(vt) <= mu * abs(vn)
    vt_plus = 0.0 if sticks else vt - mu * abs(vn) * math.copysign(1.0, vt)
    assert out.consistent and out.slip == ((0, 0) if sticks else (int(math.copysign(1, vt)), 0))
    assert out.v[:2] @ t == pytest.approx(vt_plus, abs=1e-12)
    assert out.v[:2] @ n == pytest.approx(0.0, abs=1e-12) and out.v[2] == pytest.approx(0.0, abs=1e-12)
    assert lam[0] + lam[1] == pytest.approx(m * abs(vn), rel=1e-12) and min(lam[0], lam[1]) > 0
    pt = lam[4] + lam[5]
    assert pt == pytest.approx(-m * vt if sticks else -mu * math.copysign(1, vt) * m * abs(vn), rel=1e-12)
    ke = 0.5 * m * (vt ** 2 + vn ** 2)
    assert 0.5 * out.v @ M @ out.v == pytest.approx(0.5 * m * vt_plus ** 2, rel=1e-12, abs=1e-15) and ke > 0.5 * m * vt_plus ** 2


def test_heel_strikes_match_a_brute_force_enumeration_of_coulomb_impacts(biped, strikes):
    """At Table II's impacts with random extra velocities and random mu: the impact with friction is one of
    the consistent solutions that every normal active set x every foot state finds (each its own KKT
    system), and it is consistent exactly when one exists; Coulomb's law read off its momentum jump
    holds; its energy never increases."""
    assert len(strikes) >= 6
    n_slid = n_stuck = 0
    for q, names, locked, M, A, (uni, slip_rows, eq), mu, vm, out in _perturbed_impacts(biped, strikes, seed=7):
        loose = _brute_force(M, A, vm, uni, slip_rows, eq, mu, tol_p=1e-7, tol_v=1e-8)
        if out.consistent:
            assert any(np.allclose(out.v, v, rtol=0, atol=1e-8) and all(c[f] == s for f, s in enumerate(out.slip) if s)
                       for v, c in loose)
            pn, pt = _from_momentum(M, A, vm, out.v, uni, slip_rows, eq)
            assert _coulomb_violations(A, out.v, pn, pt, uni, mu, out.slip, 1e-7, 1e-8) == []
            n_slid += any(out.slip)
            n_stuck += not any(out.slip)
        else:
            assert _brute_force(M, A, vm, uni, slip_rows, eq, mu, tol_p=1e-11, tol_v=1e-12) == []
        assert out.v @ M @ out.v <= vm @ M @ vm * (1 + 1e-12)
    assert n_slid >= 5 and n_stuck >= 1  # both kinds of outcome were checked


def test_a_large_mu_gives_eq5_exactly(biped, strikes):
    """Where eq. (5)'s impulses lie in the cone of mu = 1e4, the impact with friction is eq. (5) bit for bit.
    Where they do not, a foot leaves the ground (no normal impulse) with a tangential impulse, outside any
    finite cone: that foot is then free (no tangential impulse), the rest as eq. (5) holds it."""
    same = free = 0
    for q, qd, names, locked in strikes:
        out = friction_impact(biped, q, qd, names, locked=locked, mu=1e4)
        v, lam = impact(biped, q, qd, names, locked=locked, return_impulse=True)
        uni, slip_rows, eq = _rows(names, locked)
        got = dict(zip(uni + slip_rows + eq, lam))
        pn = [sum(got.get(i, 0.0) for i in (2 * f, 2 * f + 1)) for f in (0, 1)]
        pt = [sum(got.get(4 + i, 0.0) for i in (2 * f, 2 * f + 1)) for f in (0, 1)]
        assert out.consistent
        if all(abs(pt[f]) <= 1e4 * pn[f] for f in (0, 1)):
            assert out.slip == (0, 0) and np.array_equal(out.v, v) and np.array_equal(out.impulses, lam)
            same += 1
        else:
            lifting = [f for f in (0, 1) if abs(pt[f]) > 1e4 * pn[f]]
            assert all(pn[f] <= 1e-9 and abs(pt[f]) > 0 for f in lifting)
            mine = dict(zip(out.rows, out.impulses))
            assert all(mine.get(4 + i, 0.0) == 0.0 for f in lifting for i in (2 * f, 2 * f + 1))
            free += 1
    assert same >= len(strikes) - 3 and same >= 5


def test_after_a_sliding_impact_the_foot_slips_that_way_in_the_flow(biped):
    """A rollout with mu = 0.6 (Table II in `ideal`, which slides): every impact's impulse lies in the cone
    (max_impact_friction_ratio <= mu), and a foot that slid out of an impact enters the flow slipping in
    that direction (the selected mode's slip sign; the impact recomputed from the event's state)."""
    mu = 0.6
    res, calls = _recorded(biped, friction=mu, duration=4.0, spied="apply_impacts")
    assert res.metrics.max_impact_friction_ratio <= mu + 1e-9
    slid = 0
    for old, x, arrivals, x_out, new in calls:
        q, qd, names, locked = _impact_args(old, x, arrivals)
        out = friction_impact(biped, q, qd, names, locked=locked, mu=mu)
        assert out.consistent
        assert np.allclose(out.v, x_out[9:], rtol=0, atol=1e-9)
        A, _ = biped.constraint_rows(q, out.v)
        for f in (0, 1):
            if out.slip[f] and new.act >> 2 * f & 0b11:
                row = 4 + (2 * f if new.act >> 2 * f & 1 else 2 * f + 1)
                if abs(A[row] @ out.v) > SLIP_VEL_TOL:
                    assert new.slip[f] == out.slip[f]
                    slid += 1
    assert slid >= 3


def test_a_sliding_impact_minimizes_the_gauss_function_with_the_friction_dissipation(biped, strikes):
    """Given its normal impulses P_n,i, a sliding impact's v+ is the minimizer of Gauss's function plus
    Moreau's friction dissipation, 1/2 (v - v-)^T M (v - v-) + sum over sliding points mu P_n,i |J_t,i v|,
    subject to the impact's other constraints (normal rows >= 0, the no-slip rows of the sticking feet that
    took a normal impulse and the locked knees = 0): a convex problem, solved here by scipy's SLSQP (|.| split
    as z >= +-J_t v)."""
    from scipy.optimize import minimize

    checked = 0
    for q, names, locked, M, A, (uni, slip_rows, eq), mu, vm, out in _perturbed_impacts(biped, strikes, seed=11):
        if not out.consistent or not any(out.slip):
            continue
        lam = dict(zip(out.rows, out.impulses))
        sliding = [i for i in range(4) if i in uni and out.slip[_foot_of(i)] and lam[i] > 0]
        loaded = [sum(lam.get(i, 0.0) for i in (2 * f, 2 * f + 1)) > 0 for f in (0, 1)]
        held = [r for r in slip_rows if not out.slip[(r - 4) // 2] and loaded[(r - 4) // 2]] + eq
        n = len(sliding)
        weights = np.array([mu * lam[i] for i in sliding])

        def f(x, vm=vm, M=M, weights=weights):
            d = x[:9] - vm
            return 0.5 * d @ M @ d + weights @ x[9:]

        def grad(x, vm=vm, M=M, weights=weights):
            return np.r_[M @ (x[:9] - vm), weights]

        J = np.array([A[4 + i] for i in sliding]).reshape(n, 9)
        cons = [{"type": "ineq", "fun": lambda x, r=r, A=A: A[r] @ x[:9]} for r in uni]
        indep: list[int] = []
        for r in held:  # independent rows only (a flat foot's two no-slip rows are one): SLSQP needs them
            if np.linalg.matrix_rank(A[indep + [r]], tol=1e-9) > len(indep):
                indep.append(r)
        cons += [{"type": "eq", "fun": lambda x, r=r, A=A: A[r] @ x[:9]} for r in indep]
        cons += [{"type": "ineq", "fun": lambda x, J=J: x[9:] - J @ x[:9]},
                 {"type": "ineq", "fun": lambda x, J=J: x[9:] + J @ x[:9]}]
        x0 = np.r_[vm, np.abs(J @ vm)]
        sol = minimize(f, x0, jac=grad, constraints=cons, method="SLSQP", options={"ftol": 1e-13, "maxiter": 500})
        assert sol.success, sol.message
        assert np.allclose(sol.x[:9], out.v, rtol=0, atol=1e-5)
        checked += 1
    assert checked >= 5


def _foot_of(i):
    return 0 if i < 2 else 1


def test_the_combinations_share_their_held_solutions_with_the_same_numbers(biped, strikes):
    """The impact solver keeps each held set's solution for the combinations that share it (per set and
    the slip signs of its sliding points): every stick/slide combination solved on one solver after all the
    others (in reverse order) gives the same doubles as that combination alone on a fresh solver."""
    from walktune.contact.impact_friction import _Solver

    shared_hits = 0
    for q, names, locked, M, A, (uni, slip_rows, eq), mu, vm, _ in _perturbed_impacts(biped, strikes, seed=3):
        feet = [f for f in (0, 1) if any(2 * f + k in uni for k in (0, 1))]
        combos = list(product(*[(0, 1, -1) if f in feet else (0,) for f in (0, 1)]))
        shared = _Solver(M, A, vm, uni, slip_rows, eq, mu)
        got = {c: shared.solve(c) for c in reversed(combos)}
        for c in combos:
            v, lam, viol = _Solver(M, A, vm, uni, slip_rows, eq, mu).solve(c)
            v2, lam2, viol2 = got[c]
            assert np.array_equal(v, v2) and lam == lam2 and viol == viol2
        fresh_sets = 0
        for c in combos:
            s = _Solver(M, A, vm, uni, slip_rows, eq, mu)
            s.solve(c)
            fresh_sets += len(s._memo)
        shared_hits += fresh_sets > len(shared._memo)
    assert shared_hits >= 5  # the sharing was exercised


def test_the_active_set_steps_pick_numpys_min_and_argmin():
    """The active-set steps of the impact solver pick the most pulling impulse (or most approaching rate)
    from a Python list as numpy's min and argmin do (ties: the first; a NaN: the least, at its first
    occurrence; an empty list: nothing to release), by brute force over random lists."""
    from walktune.contact.impact_friction import _least

    rng = np.random.default_rng(5)
    assert _least([]) == (0.0, -1)
    for _ in range(2000):
        n = int(rng.integers(1, 7))
        vals = rng.choice([-2.0, -1e-9, 0.0, 1e-12, 3.0, np.nan, -np.inf], size=n).tolist()
        low, at = _least(vals)
        arr = np.array(vals)
        want_low, want_at = float(arr.min()), int(np.argmin(arr))
        assert at == want_at
        assert low == want_low or (math.isnan(low) and math.isnan(want_low))
