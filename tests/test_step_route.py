"""`walktune stability --method exact`'s step route (`walktune.stability.sensitivity.symmetric`): a symmetric gait's
fixed point from Newton on its step map and one step on the stride, DP = DG^2, against the stride's own Newton
(`find_fixed_point_exact`, the route before it) and the finite-difference oracle of the stride map; a limping gait
takes the stride route."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import walktune as wt
from walktune.config import load_initial_states
from walktune.config.paths import repo_configs_dir
from walktune.stability import analyze
from walktune.stability.analysis import prepare_with_events
from walktune.stability.fixed_point import jacobian
from walktune.stability.floquet import multipliers_of
from walktune.stability.sensitivity.newton import REUSE_STEP, find_fixed_point_exact
from walktune.stability.sensitivity.score_point import trial_is_symmetric
from walktune.stability.sensitivity.symmetric import MISMATCH, confirmed, exact_fixed_point, find_fixed_point_symmetric

GAITS = {"fig5_joints": ("table2_fast", "fig5", "joints"), "table2_ideal": ("table2", "fig4", "ideal"),
         "fig6_ideal": ("table2_slow", "fig6", "ideal")}
_CACHE: dict = {}


def _warm(name):
    """(P, z0, the warm-up's events, the gait's (gains, q0, mode, contact)) of `prepare_with_events`, as `analyze`."""
    if name not in _CACHE:
        gfile, init, mode = GAITS[name]
        biped = wt.Biped.default()
        g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
        q0 = wt.initial_state(init, biped)
        contact = load_initial_states()[init].contact
        P, z0, events = prepare_with_events(biped, g, q0, actuation=mode, touching=contact)
        _CACHE[name] = (P, z0, events, (biped, g, q0, mode, contact))
    return _CACHE[name]


@pytest.mark.parametrize("name", ["fig5_joints", "table2_ideal"])
def test_a_symmetric_gaits_step_route_gives_the_strides_fixed_point_and_multipliers(name):
    """The Fig. 5 gait in `joints` (the gait of the largest measured |DG^2 - DP|) and Table II in `ideal` are
    symmetric: the route is the step map's; its fixed point is the stride Newton's to 1e-10 (both converged to the
    stride map's residual 1e-10, measured here by a plain rollout), the period to 1e-10 s; its multipliers
    (DG^2) within 1e-6 of the stride's exact ones and within 1e-5 of the stride map's central differences
    (test_exact_stride's floquet_max bound), floquet_max within 1e-7; DG^2 within the stated `MISMATCH` of DP."""
    P, z0, events, _ = _warm(name)
    assert trial_is_symmetric(P, events, z0)
    fp, route = exact_fixed_point(P, z0, events)  # confirm=True: the residual measured by one more rollout
    stride = find_fixed_point_exact(P, z0, reuse_step=REUSE_STEP)
    assert route == "step map" and fp.converged and stride.converged
    assert np.linalg.norm(fp.z - stride.z) < 1e-10
    assert fp.period == pytest.approx(stride.period, abs=1e-10)
    c = P(fp.z)  # the return map's own rollout: the stride's residual at the returned z
    assert c.ok and np.linalg.norm(c.z - fp.z) == fp.residual <= 1e-10
    A, DP = fp.linearization.A, stride.linearization.A
    assert np.abs(A - DP).max() <= MISMATCH * np.abs(A).max()
    mu, mu_stride = multipliers_of(A)[0], multipliers_of(DP)[0]
    assert np.abs(mu - mu_stride).max() < 1e-6
    assert abs(abs(mu[0]) - abs(mu_stride[0])) < 1e-7
    fd = jacobian(P, stride.z)
    assert fd.ok and np.abs(mu - multipliers_of(fd.A)[0]).max() < 1e-5
    # the indicators' rows: C_G DG against the stride's exact C, within the same stated bound
    C, C_stride = fp.linearization.C, stride.linearization.C
    assert np.abs(C - C_stride).max() <= MISMATCH * np.abs(A).max()


def test_the_step_routes_unconfirmed_residual_is_a_bound_of_the_measured_one():
    """confirm=False: the residual is the linear model's prediction (below 1e-10), and the rollout a caller makes
    from z (`confirmed`, what `analyze` does with its coordinate-scale rollout) measures the reported one, below
    1e-10 too (the prediction is no bound of it: the measured residual carries the rollout's round-off, which the
    kernels in the cache move); from a z moved by 1e-6 it measures more than the tolerance and gives None
    (`analyze` then takes the stride's Newton)."""
    P, z0, events, _ = _warm("fig5_joints")
    fp = find_fixed_point_symmetric(P, z0, reuse_step=REUSE_STEP, confirm=False)
    assert fp is not None
    measured = confirmed(P, fp, P.rollout(fp.z, 1.05 * fp.period))
    assert fp.residual <= 1e-10 and measured is not None and measured.residual <= 1e-10
    assert measured.residual == float(np.linalg.norm(P(fp.z).z - fp.z))
    moved = dataclasses.replace(fp, z=fp.z + 1e-6)
    assert confirmed(P, moved, P.rollout(moved.z, 1.05 * fp.period)) is None


def test_a_limping_gait_takes_the_stride_route():
    """The Fig. 6 gait in `ideal` limps (its mirrored left strikes 0.66 from z0, docs/stability.md): not symmetric
    by the warm-up's strikes, so `exact_fixed_point` is the stride's Newton, to the bit, and `analyze` reports the
    route 'stride'."""
    P, z0, events, (biped, g, q0, mode, contact) = _warm("fig6_ideal")
    assert not trial_is_symmetric(P, events, z0)
    fp, route = exact_fixed_point(P, z0, events)
    stride = find_fixed_point_exact(P, z0, reuse_step=REUSE_STEP)
    assert route == "stride" and np.array_equal(fp.z, stride.z) and fp.residual == stride.residual
    assert np.array_equal(fp.linearization.A, stride.linearization.A)
    rep = analyze(biped, g, q0, actuation=mode, touching=contact, parts=(), method="exact")
    assert rep.status == "ok" and rep.route == "stride" and rep.floquet_max == pytest.approx(0.1722, abs=1e-4)


def test_the_step_route_forced_on_a_limp_refuses_its_symmetric_orbit():
    """Forced onto the limping Fig. 6 gait (past the warm-up's gate), the step map's Newton converges, but to the
    symmetric orbit the limp left: 0.31 from z0 and unstable (rho(DG) 2.6, measured); each of the route's own checks
    refuses it, the distance from z0 (`SYMMETRY_GATE`) and, with that gate lifted, rho(DG) >= 1."""
    from walktune.stability.sensitivity.symmetric import STEP_TOL

    P, z0, _, _ = _warm("fig6_ideal")
    G = P.with_section("step")
    own = find_fixed_point_exact(G, z0, tol=STEP_TOL, reuse_step=REUSE_STEP)
    assert own.converged and np.linalg.norm(own.z - z0) > 0.1
    assert np.max(np.abs(np.linalg.eigvals(own.linearization.A))) > 1.0
    assert find_fixed_point_symmetric(P, z0, reuse_step=REUSE_STEP) is None
    assert find_fixed_point_symmetric(P, z0, reuse_step=REUSE_STEP, gate=1.0) is None


def test_analyze_reports_a_symmetric_gaits_step_route_with_the_strides_measured_residual():
    """`analyze(method='exact')` (what `walktune stability --method exact` runs) on the Fig. 5 gait in `joints`:
    route 'step map', the residual the stride map's at the reported z (a plain rollout's, to the bit), the
    period and step length the stride's crossing's there; fd's report has no route."""
    P, _, _, (biped, g, q0, mode, contact) = _warm("fig5_joints")
    rep = analyze(biped, g, q0, actuation=mode, touching=contact, parts=(), method="exact")
    assert rep.status == "ok" and rep.route == "step map" and rep.to_dict()["route"] == "step map"
    c = P(rep.z_star)
    assert rep.fixed_point_residual == float(np.linalg.norm(c.z - rep.z_star)) <= 1e-10
    assert rep.period == c.period and rep.step_length == c.indicators["step_length"]


def test_the_first_steps_traced_stride_gives_the_step_maps_own_iterate_to_the_bit():
    """`symmetric._one_step` takes G(z1), DG(z1) and P(z1) from one traced stride rollout from z1 (its first half
    is G's own rollout: the fixed RK4 steps do not depend on the rollout's length): the same iterate, residual and
    DG to the bit as the step map's own Newton (`find_fixed_point_exact` on G, one step, `STEP_TOL`), and P(z1)
    the return map's own crossing to the bit; one stride rollout, against the step map's traced half stride and
    a plain stride rollout."""
    from walktune.stability.sensitivity.newton import exact_linearization
    from walktune.stability.sensitivity.symmetric import STEP_TOL, _one_step

    P, z0, _, _ = _warm("fig5_joints")
    G = P.with_section("step")
    first = exact_linearization(G, z0)
    calls = P.calls
    got = _one_step(P, G, z0, first, STEP_TOL, "lanes")
    assert got is not None and P.calls == calls + 1
    step, cP = got
    own = find_fixed_point_exact(G, z0, tol=STEP_TOL, reuse_step=REUSE_STEP, first=first)
    assert own.iterations == step.iterations == 1 and np.array_equal(own.z, step.z) and own.residual == step.residual
    assert np.array_equal(own.linearization.A, step.linearization.A)
    assert np.array_equal(own.linearization.C, step.linearization.C)
    c = P(step.z)
    assert np.array_equal(cP.z, c.z) and cP.period == c.period and cP.indicators == c.indicators


def test_the_stability_command_names_the_route(capsys):
    """`walktune stability --method exact --quick`: the JSON's route, and the text's Newton line naming the step map
    for the symmetric Fig. 5 gait in `joints`; `--method fd` has no route."""
    import json

    from walktune.cli import main

    args = ["stability", "--gains", "table2_fast", "--initial", "fig5", "--actuation", "joints", "--quick"]
    assert main([*args, "--method", "exact", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["route"] == "step map" and data["fixed_point_residual"] <= 1e-10
    assert main([*args, "--method", "exact"]) == 0
    text = capsys.readouterr().out
    assert "Newton iterations: on the step map (a symmetric gait), the last on the stride" in text
    assert "through one step, squared: the stride of a symmetric gait" in text
    assert main([*args, "--method", "fd", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["route"] == ""


def test_stride_jacobian_takes_the_strides_own_route_and_is_refused_without_the_exact_method(capsys):
    """`--stride-jacobian`: the symmetric Fig. 5 gait in `joints` then takes the stride's Newton and DP (route
    'stride'), whose floquet_max the step route matches to its stated bound; with fd it is one line, exit 2."""
    import json

    from walktune.cli import main

    args = ["stability", "--gains", "table2_fast", "--initial", "fig5", "--actuation", "joints", "--quick", "--json"]
    assert main([*args, "--method", "exact"]) == 0
    step = json.loads(capsys.readouterr().out)
    assert main([*args, "--method", "exact", "--stride-jacobian"]) == 0
    stride = json.loads(capsys.readouterr().out)
    assert step["route"] == "step map" and stride["route"] == "stride"
    assert stride["fixed_point_residual"] <= 1e-10
    assert abs(step["floquet_max"] - stride["floquet_max"]) <= MISMATCH * stride["floquet_max"]
    assert main([*args, "--method", "fd", "--stride-jacobian"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--stride-jacobian: it chooses the exact method's route" in err, err
