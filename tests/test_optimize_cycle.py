"""walktune.optimize.cycle (`walktune optimize --form cycle`): the limit-cycle node's derivatives against
central differences (of the node's own values at x +- h, and along the fixed point through the exact Newton at
g +- h), a small optimisation the simulator verifies, the floquet bound binding, bad input."""
from __future__ import annotations

import json

import numpy as np
import pytest

import walktune as wt
from walktune.cli import main
from walktune.config import load_initial_states
from walktune.optimize.cycle import CycleProblem, leading_eigen, rho_gradient
from walktune.optimize.cycle_refine import refine_cycle
from walktune.optimize.selection import GainSelection
from walktune.stability import prepare
from walktune.stability.sensitivity.newton import find_fixed_point_exact

from _cycle_fd import check_columns

NAMES = ("k_d2@1", "th_l@1", "th_b")  # N m/rad, deg, deg


def _selection(gains, low=(0.5, -8.0, -6.0), high=(2.0, 8.0, 6.0)):
    """NAMES around their values: gains x [0.5, 2], angles +- 8 and 6 degrees."""
    st = np.array([gains.get(n) for n in NAMES])
    lo = np.array([st[0] * low[0], st[1] + low[1], st[2] + low[2]])
    hi = np.array([st[0] * high[0], st[1] + high[1], st[2] + high[2]])
    return GainSelection(NAMES, st, lo, hi, "test")


@pytest.fixture(scope="module")
def node(biped, table2):
    """The node of Table II's ideal gait from fig4 at its exact fixed point."""
    P, z0 = prepare(biped, table2, wt.initial_state("fig4", biped), actuation="ideal",
                    touching=load_initial_states()["fig4"].contact)
    fp = find_fixed_point_exact(P, z0)
    assert fp.converged
    prob = CycleProblem(P0=P, gains=table2, selection=_selection(table2))
    return prob, prob.x0(fp.z), fp


@pytest.mark.parametrize("seed, pair", [(3, False), (5, True)])
def test_leading_eigen_gradient_of_a_matrix_family_against_central_differences(seed, pair):
    """d rho of A(t) = A0 + t A1 from the eigenvector formula (DJ = A1 v): against the central difference of
    the spectral radii, for a real leading eigenvalue (seed 3) and a complex pair (seed 5)."""
    rng = np.random.default_rng(seed)
    A0, A1 = rng.normal(size=(5, 5)), rng.normal(size=(5, 5))
    lam, v, w = leading_eigen(A0)
    assert (abs(lam.imag) > 1e-3) == pair
    # DJ's columns are d A / d t applied to Re v and Im v: one column for the one parameter t
    got = rho_gradient(lam, v, w, (A1 @ v.real)[:, None], (A1 @ v.imag)[:, None])[0]
    h = 1e-6
    fd = (np.abs(np.linalg.eigvals(A0 + h * A1)).max() - np.abs(np.linalg.eigvals(A0 - h * A1)).max()) / (2 * h)
    assert got == pytest.approx(fd, rel=1e-7)


def test_node_jacobian_against_central_differences(node):
    """Every row of the node (cot, closure, speed, rho) along every gain and two z directions: the exact rows
    and the eigenvector difference of rho against central differences of the node's own values."""
    prob, x, _ = node
    pt = prob.evaluate(x)
    assert pt.ok and np.abs(pt.closure).max() < 1e-9
    exact = np.vstack([pt.jacobian, prob.rho_jacobian(x)])
    check_columns(prob, x, exact, [0, 1, 2, prob.n, prob.n + 3])


@pytest.mark.slow  # six exact fixed points, about 15 s
def test_gradients_along_the_fixed_point_against_the_exact_newton(node):
    """The total derivatives along the limit cycle that IPOPT's KKT system sees (the implicit function theorem
    on the closure rows: dz*/du = -(A - I)^-1 B) of cot, speed and floquet_max: against central differences of
    the fixed points re-solved by the exact Newton at g +- h."""
    prob, x, fp = node
    pt = prob.evaluate(x)
    n, dim = prob.n, prob.dim
    J = pt.jacobian
    drho = prob.rho_jacobian(x)
    dz = -np.linalg.solve(J[1:1 + dim, n:], J[1:1 + dim, :n])  # (dim, n)
    total = {"cot": J[0, :n] + J[0, n:] @ dz, "speed": J[-1, :n] + J[-1, n:] @ dz, "rho": drho[:n] + drho[n:] @ dz}
    for j in range(n):
        # 1e-5 (scaled gain, rad): at 1e-4 of th_l@1 the numerical map has a kink (an RK4 step of the replay
        # changes) that moves the central difference of rho by 6 %; the fixed points' 1e-10 residual / h stays
        # below 1e-5
        h = 1e-5
        out = []
        for sign in (1, -1):
            xs = x.copy()
            xs[j] += sign * h
            f = find_fixed_point_exact(prob.map_at(xs), x[n:] + sign * h * dz[:, j])
            assert f.converged
            q = prob.evaluate(np.r_[xs[:n], f.z])
            out.append({"cot": q.cot, "speed": q.speed, "rho": float(np.abs(np.linalg.eigvals(f.linearization.A)).max())})
        for key in ("speed", "rho"):
            fd = (out[0][key] - out[1][key]) / (2 * h)
            assert total[key][j] == pytest.approx(fd, rel=1e-3, abs=1e-6), (NAMES[j], key)
        # cot_positive integrates max(u omega, 0): kinks where a joint's power changes sign (a looser check)
        fd = (out[0]["cot"] - out[1]["cot"]) / (2 * h)
        assert total["cot"][j] == pytest.approx(fd, rel=1e-2, abs=1e-5), NAMES[j]


@pytest.fixture(scope="module")
def free(biped, table2):
    """The small problem without a binding stability bound (bound 10)."""
    return _solve(biped, table2, bound=10.0)


def _solve(biped, gains, *, bound):
    q0 = wt.initial_state("fig4", biped)
    return refine_cycle(biped=biped, gains=gains, selection=_selection(gains), actuation="ideal", q0=q0,
                        touching=load_initial_states()["fig4"].contact, start_name="fig4", speed=0.70,
                        speed_tol=0.03, bound=bound, max_iter=15, tol=1e-5)


def _floquet_by_the_cli(tmp_path, capsys, res, name):
    """floquet_max of the result's gains as `walktune stability --quick --json` computes it."""
    out = tmp_path / f"{name}.yaml"
    res.gains.to_yaml(out)
    capsys.readouterr()
    assert main(["stability", "--gains", str(out), "--actuation", "ideal", "--quick", "--json"]) == 0
    return json.loads(capsys.readouterr().out)["floquet_max"]


@pytest.mark.slow  # an IPOPT run on the node and four 20 s verifications, about a minute
def test_small_problem_lowers_cot_and_verifies(free):
    """Three gains of Table II's ideal gait from fig4 at 0.70 +- 0.03 m/s: IPOPT lowers the stride's cot and
    the simulator verifies the result (its gait walks on the node's orbit)."""
    res = free
    assert res.verified, res.verification.summary() if res.verification else res.status
    sim = res.verification.sim
    assert sim["cot_stride"] < res.start["cot_stride"] - 1e-3
    assert 0.70 - 0.035 <= sim["speed"] <= 0.70 + 0.035
    assert res.nlp_cot == pytest.approx(sim["cot_stride"], rel=0.02)


@pytest.mark.slow  # two IPOPT runs and their verifications, about two minutes
def test_the_floquet_bound_binds(free, biped, table2, tmp_path, capsys, caplog):
    """A bound below the free optimum's floquet_max: the result's floquet_max, as `walktune stability` computes
    it from the written gains, stays within the bound (+ the verification's tolerance of the node's fixed
    point), and the free optimum's was above it. The start is far from the bound (its round runs without the
    rho row), and the round runs again with the row once a stride comes near it."""
    import logging

    rho_free = _floquet_by_the_cli(tmp_path, capsys, free, "free")
    bound = round(0.8 * rho_free, 3)
    caplog.set_level(logging.INFO, logger="walktune.optimize.cycle_refine")
    res = _solve(biped, table2, bound=bound)
    assert "round 1: a stride reached floquet_max" in caplog.text and "again with the bound" in caplog.text
    assert res.verified, res.verification.summary() if res.verification else res.status
    rho = _floquet_by_the_cli(tmp_path, capsys, res, "bound")
    assert rho_free > bound + 0.01
    assert rho <= bound + 2e-3


@pytest.mark.parametrize("args, expected", [
    (["--form", "cycle", "--step", "0.002"], "--form cycle does not take --step 0.002: the RK4 step of --form rk4"),
    (["--form", "cycle", "--objective", "cot_absolute"], "--form cycle does not take --objective cot_absolute"),
    (["--form", "cycle", "--rounds", "2"], "--form cycle does not take --rounds 2"),
    (["--floquet-bound", "0.4"], "--floquet-bound 0.4: only --form cycle bounds floquet_max"),
])
def test_cli_options_of_the_other_form_are_one_line_exit_2(tmp_path, capsys, args, expected):
    code = main(["optimize", "--actuation", "ideal", *args, "--out", str(tmp_path / "o.yaml")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and expected in err, err
    assert not any(tmp_path.iterdir())


def test_cli_bad_floquet_bound_is_one_line_exit_2(tmp_path, capsys):
    code = main(["optimize", "--form", "cycle", "--floquet-bound", "-1", "--out", str(tmp_path / "o.yaml")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "--floquet-bound" in err, err


def test_without_the_stability_row_the_node_is_the_same_less_that_row(node):
    """`solve_cycle(stability=False)`'s node: the values, Jacobian and bounds of the full node without its last
    (rho) row, to the bit; rho_max the largest rho it evaluated (the spectral radius of the stride's A)."""
    from walktune.optimize.cycle_ipopt import _Node

    prob, x, _ = node
    full = _Node(prob, speed=0.7, speed_tol=0.03, bound=0.5)
    less = _Node(prob, speed=0.7, speed_tol=0.03, bound=0.5, stability=False)
    assert (full.ng, less.ng) == (prob.dim + 2, prob.dim + 1)
    assert less.rho_max == -np.inf
    np.testing.assert_array_equal(less.values(x), full.values(x)[:-1])
    np.testing.assert_array_equal(less.jacobian(x), full.jacobian(x)[:-1])
    for a, b in zip(less.bounds(), full.bounds()):
        np.testing.assert_array_equal(a, b[:-1])
    A = prob.evaluate(x).A
    assert less.rho_max == full.values(x)[-1] == np.abs(np.linalg.eigvals(A)).max()
    x2 = x.copy()
    x2[0] *= 1.01
    less.values(x2)
    assert less.rho_max == max(prob.evaluate(x).rho, prob.evaluate(x2).rho)


def test_a_stride_with_other_events_is_refused_before_its_replay(node):
    """stride_jacobian(expect=...): the stride's own events give the plain call's Jacobian to the bit; any other
    expected sequence raises EventsChanged with the events the stride took (no replay); the node rejects a
    stride so, with the reason naming the first event that differs."""
    from walktune.stability.sensitivity.stride import EventsChanged, stride_jacobian

    prob, x, fp = node
    P, z = prob.P0, fp.z
    plain = stride_jacobian(P, z)
    same = stride_jacobian(P, z, expect=plain.events)
    np.testing.assert_array_equal(same.A, plain.A)
    np.testing.assert_array_equal(same.dperiod, plain.dperiod)
    other = plain.events[:2] + ("heel:l",) + plain.events[3:]
    with pytest.raises(EventsChanged) as err:
        stride_jacobian(P, z, expect=other)
    assert err.value.kinds == plain.events
    with pytest.raises(EventsChanged):
        stride_jacobian(P, z, expect=plain.events[:-1])
    try:
        prob.events = other
        prob._cache.clear()
        pt = prob.evaluate(x)
    finally:
        prob.events = plain.events
        prob._cache.clear()
    assert not pt.ok and pt.events == plain.events
    assert pt.reason == f"the stride's events changed: event 3 is {plain.events[2]}, the start's heel:l"
