"""The exact Jacobian of the step map (`stride_jacobian` on the section 'step': right heel strike to the next
left one, mirrored) against central differences of the same return map, and the stride's multipliers as the
squares of the step's at a symmetric gait's fixed point."""
from __future__ import annotations

import numpy as np
import pytest

import walktune as wt
from walktune.config import load_initial_states
from walktune.config.paths import repo_configs_dir
from walktune.stability.fixed_point import jacobian
from walktune.stability.return_map import BipedReturnMap, strikes_of
from walktune.stability.sensitivity.newton import find_fixed_point_exact
from walktune.stability.sensitivity.stride import crossing, stride_jacobian

GAITS = {"ideal": ("table2", "fig4", "ideal"), "joints": ("tuned_efficient", "fig4", "joints")}


def _maps(name):
    """(stride map P, step map G, z0: the 10 s trial's last right strike) of a gait (a study trial's seed)."""
    gfile, init, mode = GAITS[name]
    biped = wt.Biped.default()
    g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
    res = wt.simulate(biped, g, wt.initial_state(init, biped), duration=10.0, actuation=mode,
                      touching=load_initial_states()[init].contact)
    hits = strikes_of(res.events, "r")
    P = BipedReturnMap(biped=biped, gains=g, actuation=mode, q_ref=hits[-1].q, qdot_ref=hits[-1].qdot,
                       period_guess=hits[-1].t - hits[-2].t)
    return P, P.with_section("step"), P.coords.reduce(hits[-1].q, hits[-1].qdot)


def _rho(A):
    return float(np.max(np.abs(np.linalg.eigvals(A))))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ideal", "joints"])
def test_the_step_maps_exact_jacobian_matches_central_differences(name):
    """DG at the trial's strike (one traced step, its replay; the mirrored left strike's reduced rows) agrees with
    the step map's own central differences to 1e-6 of its largest entry (the stride's test, test_exact_stride),
    its indicator rows alike; its crossing is the step map's, to the bit, and its events end at the left strike."""
    _, G, z0 = _maps(name)
    J = stride_jacobian(G, z0)
    fd = jacobian(G, z0)
    assert fd.ok and J.events[-1] == "strike:heel_l" and "strike:heel_r" not in J.events
    assert np.abs(J.A - fd.A).max() <= 1e-6 * np.abs(fd.A).max()
    assert np.abs(J.C - fd.C).max() <= 1e-6 * np.abs(fd.C).max()
    c = G(z0)
    for other in (J.crossing, crossing(G, z0)):
        assert np.array_equal(other.z, c.z) and other.period == c.period and other.indicators == c.indicators


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ideal", "joints"])
def test_a_symmetric_gaits_stride_multipliers_are_the_squares_of_its_steps(name):
    """Table II in `ideal` and tuned_efficient in `joints` are left-right symmetric: the step map's fixed point
    (Newton, exact DG, to 1e-11) is the stride map's, and there the stride's exact DP is DG^2 (P = G o G), so
    floquet_max rho(DP) = rho(DG)^2. Not to the bit: the stride's rollout carries on from its left strike with
    the held foot's drift (gaps 1.9e-9, rates 1.7e-8 off the contact set in `joints`), which G's chart
    re-solves at its start; measured, the fixed points 4.3e-8 / 1.4e-8 apart, DG^2 within 1.5e-6 / 1.4e-7 of DP
    (of its largest entry) and rho^2 within 3.9e-8 / 2.0e-8 of rho (`joints` / `ideal`): far below the
    study score's bound (`score_point.SCORE_BOUND`, 1e-3) and the finite-difference oracle's 1e-6."""
    P, G, z0 = _maps(name)
    step = find_fixed_point_exact(G, z0, tol=1e-11, max_iter=12)
    stride = find_fixed_point_exact(P, z0, tol=1e-11, max_iter=12)
    assert step.converged and stride.converged
    assert np.linalg.norm(step.z - stride.z) < 1e-7
    DG, DP = step.linearization.A, stride.linearization.A
    assert np.abs(DG @ DG - DP).max() <= 1e-5 * np.abs(DP).max()
    assert _rho(DG) ** 2 == pytest.approx(_rho(DP), abs=1e-7)


@pytest.mark.parametrize("section", ["stride", "step"])
def test_a_traced_crossing_is_the_plain_one_and_its_replay_the_jacobian(section):
    """`traced_crossing` gives `crossing`'s P(z) to the bit (the same fixed RK4 steps), and replaying its traced
    rollout (`stride_jacobian(traced=...)`) gives the Jacobian of a fresh trace and replay to the bit."""
    from walktune.stability.sensitivity.stride import traced_crossing

    P, G, z0 = _maps("joints")
    M = P if section == "stride" else G
    c, traced = traced_crossing(M, z0)
    plain = crossing(M, z0)
    assert traced is not None and np.array_equal(c.z, plain.z) and c.period == plain.period
    assert c.indicators == plain.indicators
    again = stride_jacobian(M, z0, traced=traced)
    fresh = stride_jacobian(M, z0)
    assert np.array_equal(again.A, fresh.A) and np.array_equal(again.C, fresh.C) and again.events == fresh.events
    assert np.array_equal(again.crossing.z, c.z)
