"""A study's exact floquet_max score from a kept Jacobian (`walktune.stability.sensitivity.score_point`):
real 10 s trial rollouts, against the converged exact Jacobian and central differences."""
from __future__ import annotations

import numpy as np
import pytest

import walktune as wt
from walktune.config import load_initial_states
from walktune.config.paths import repo_configs_dir
from walktune.stability.fixed_point import find_fixed_point
from walktune.stability.return_map import BipedReturnMap, strikes_of
from walktune.stability.scores import stability_scores
from walktune.stability.sensitivity.newton import find_fixed_point_exact
from walktune.stability.sensitivity import score_point
from walktune.stability.sensitivity.score_point import (CURVATURE_BOUND, CURVATURE_MAX, SCORE_BOUND, SCORE_STEP,
                                                        score_fixed_point, trial_is_symmetric)
from walktune.stability.sensitivity.stride import OWN_LANES, crossing, stride_jacobian

#: a trial of bench/study_stability.py (tuned_efficient's box, random sampler seed 11, trial 8): the largest
#: error measured, 3.8e-4 at a first step of 5.1e-4 (its dominant multiplier moves 0.74 per unit of z)
STUDY_TRIAL = {"b_d2@1": 284.5412275617451, "b_d3@3": 1.2869848020796961, "k_d2@1": 842.6953881146471,
               "k_d2@2": 41.4721639819705, "k_d2@3": 64.48071603095848, "k_d3@1": 22.862486829083366,
               "k_d4@1": 9.563719191710643, "k_d4@2": 11.403893730697963, "th_a@3": 5.714662012632031,
               "th_b": 81.6828291738513, "th_l@1": 71.30195833968187, "th_l@2": 110.35708441804016}
#: central differences' own error on floquet_max (docs/exact-derivatives.md: the oracle agrees to 1e-6)
FD_ERROR = 1e-6


def _trial(gfile, init, mode, params=None):
    """(gains, the 10 s trial rollout, the return map seeded at its last right strike, z0) as a study's score;
    params: a study trial's values over the gain file's."""
    biped = wt.Biped.default()
    g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
    if params is not None:
        g = g.with_values(params, source="a study trial")
    res = wt.simulate(biped, g, wt.initial_state(init, biped), duration=10.0, actuation=mode,
                      touching=load_initial_states()[init].contact)
    hits = strikes_of(res.events, "r")
    P = BipedReturnMap(biped=biped, gains=g, actuation=mode, q_ref=hits[-1].q, qdot_ref=hits[-1].qdot,
                       period_guess=hits[-1].t - hits[-2].t)
    return g, res, P, P.coords.reduce(hits[-1].q, hits[-1].qdot)


def _rho(A):
    return float(np.max(np.abs(np.linalg.eigvals(A))))


@pytest.mark.slow
@pytest.mark.parametrize("gait", [("table2_slow", "fig6", "ideal"), ("tuned_efficient", "fig4", "joints"),
                                  ("table2_fast", "fig5", "joints"), ("tuned_efficient", "fig4", "joints", STUDY_TRIAL)])
def test_the_kept_jacobian_score_is_within_its_bound_of_the_converged_one(gait):
    """From the trial's last strike z0 (Newton's first step 3.5e-4, 6.2e-4, 2.3e-4, 5.1e-4 on these gaits) the score
    keeps z0's exact DP (one traced rollout and its replay: 1 rollout of the map, no confirming one: the
    curvature bound's rule, `bounded_score`), the confirming rollout's residual at z1 (run here) is within the
    rule's bound, z0 is within SCORE_STEP of z* (Newton to 1e-11), and floquet_max is within SCORE_BOUND of the
    converged exact one and within SCORE_BOUND + fd's error of central differences at z* (the stride's rule: a
    study's score of a trial that is not symmetric, `test_a_limping_trial_takes_the_strides_rule`)."""
    g, res, P, z0 = _trial(*gait)
    calls = P.calls
    fp = score_fixed_point(P, z0)
    assert fp.converged and fp.linearization is not None and np.array_equal(fp.linearization.z, z0)
    assert P.calls - calls == 1 and len(fp.history) == 2 and fp.history[1] <= 0.1 * fp.history[0]
    assert np.linalg.norm(crossing(P, fp.z).z - fp.z) <= fp.history[1]
    kept = _rho(fp.linearization.A)
    conv = find_fixed_point_exact(P, z0, tol=1e-11, max_iter=12)
    fd = find_fixed_point(P, z0, tol=1e-10)
    assert conv.converged and fd.converged
    assert 0 < np.linalg.norm(z0 - conv.z) < SCORE_STEP and np.linalg.norm(fp.z - conv.z) < 1e-6
    assert kept != _rho(conv.linearization.A)            # the kept DP is not the converged one
    assert abs(kept - _rho(conv.linearization.A)) <= SCORE_BOUND
    assert abs(kept - _rho(fd.linearization.A)) <= SCORE_BOUND + FD_ERROR


def test_a_step_above_the_score_step_falls_back_to_the_former_search():
    """With score_step below Newton's first step (6.2e-4 for tuned_efficient in joints) the rule does not hold:
    the score is the former search's (tol 1e-8, DP kept within 1e-4, no confirming rollout, on the same kernels), to the bit."""
    _, _, P, z0 = _trial("tuned_efficient", "fig4", "joints")
    fp = score_fixed_point(P, z0, score_step=1e-5)
    old = find_fixed_point_exact(P, z0, tol=1e-8, max_iter=6, reuse_step=1e-4, confirm=False, kernels=OWN_LANES)
    assert fp.converged and old.converged and not np.array_equal(fp.linearization.z, z0)
    assert np.array_equal(fp.linearization.A, old.linearization.A) and fp.history == old.history


def _counted(monkeypatch):
    """The rollouts' lengths (s) of every return map from here on (stride or step)."""
    lengths: list[float] = []
    plain = BipedReturnMap.rollout

    def rollout(self, z, duration, *args, **kw):
        lengths.append(duration)
        return plain(self, z, duration, *args, **kw)

    monkeypatch.setattr(BipedReturnMap, "rollout", rollout)
    return lengths


@pytest.mark.slow
@pytest.mark.parametrize("gait, at", [(("tuned_efficient", "fig4", "joints"), "z0"), (("table2_fast", "fig5", "joints"), "z0"),
                                      (("table2", "fig4", "ideal"), "z0"),
                                      (("tuned_efficient", "fig4", "joints", STUDY_TRIAL), "z1")])
def test_a_symmetric_trials_score_takes_the_step_map(gait, at, monkeypatch):
    """On a symmetric trial (its next left strike, mirrored, near z0: `trial_is_symmetric`) the score squares the
    step map's exact DG: two rollouts of about a step (a traced one and the confirming one, under 0.6 of the
    stride time each) and nothing of the stride's; DG is z0's, or z1's (the confirming rollout replayed) when
    2 r1 / |dz| is above CURVATURE_BOUND (the study trial: 7.9e-4; z0's DG^2 was 1.2e-3 off there), A is DG DG of
    the step map's own Jacobian there, to the bit; z1 is within SCORE_STEP of the stride's z* (Newton to 1e-11)
    and floquet_max within SCORE_BOUND of the converged exact one and within SCORE_BOUND + fd's error of
    central differences at z*; the study score (`stability_scores`, exact_quick) is that value."""
    g, res, P, z0 = _trial(*gait)
    assert trial_is_symmetric(P, res.events, z0)
    lengths = _counted(monkeypatch)
    fp = score_fixed_point(P, z0, symmetric=True)
    assert len(lengths) == 2 and max(lengths) < 0.6 * P.period_guess
    assert fp.converged and fp.linearization is not None
    assert len(fp.history) == 2 and fp.history[1] <= 0.1 * fp.history[0]
    curved = 2 * fp.history[1] / np.linalg.norm(fp.z - z0) > CURVATURE_BOUND
    assert curved == (at == "z1")
    assert np.array_equal(fp.linearization.z, fp.z if curved else z0)
    DG = stride_jacobian(P.with_section("step"), fp.linearization.z).A
    assert np.array_equal(fp.linearization.A, DG @ DG)
    kept = _rho(fp.linearization.A)
    monkeypatch.undo()
    conv = find_fixed_point_exact(P, z0, tol=1e-11, max_iter=12)
    fd = find_fixed_point(P, z0, tol=1e-10)
    assert conv.converged and fd.converged
    assert np.linalg.norm(fp.z - conv.z) < SCORE_STEP
    assert abs(kept - _rho(conv.linearization.A)) <= SCORE_BOUND
    assert abs(kept - _rho(fd.linearization.A)) <= SCORE_BOUND + FD_ERROR
    score = stability_scores(None, g, res, actuation=gait[2], slope=0.0, names=["floquet_max"], method="exact_quick")
    assert score["floquet_max"] == kept


@pytest.mark.slow
def test_a_limping_trial_takes_the_strides_rule(monkeypatch):
    """Table II from fig6 in `ideal` limps (its left strikes, mirrored, 0.66 from its right ones): not symmetric,
    so the study score is the stride's rule's, to the bit; forced onto the step route, the step map has no
    fixed point near z0 (Newton's step above SCORE_STEP after the traced step, no confirming step rollout) and
    the score falls back to the stride's rule, to the bit (a traced step and a traced stride, no confirming
    rollout)."""
    g, res, P, z0 = _trial("table2_slow", "fig6", "ideal")
    assert not trial_is_symmetric(P, res.events, z0)
    stride = score_fixed_point(P, z0)
    score = stability_scores(None, g, res, actuation="ideal", slope=0.0, names=["floquet_max"], method="exact_quick")
    assert score["floquet_max"] == _rho(stride.linearization.A)
    lengths = _counted(monkeypatch)
    forced = score_fixed_point(P, z0, symmetric=True)
    assert np.array_equal(forced.linearization.A, stride.linearization.A) and forced.history == stride.history
    assert len(lengths) == 2 and lengths[0] < 0.6 * P.period_guess < lengths[1]


def test_a_limping_trials_score_is_one_traced_stride_and_the_confirming_rules_value(monkeypatch):
    """The limping fig6 gait in `ideal` (not symmetric: the stride's rule): the score rolls the map out once
    (`BipedReturnMap.calls`; a traced rollout about one stride long) and keeps DP(z0) bit for bit as the rule
    with the confirming rollout does (`bounded_score` turned off: one rollout more, the same A); that
    rollout's residual at z1 is within the curvature bound's r1 (and 2 r1 / |dz|^2 is far below
    CURVATURE_MAX); floquet_max is within SCORE_BOUND + fd's error of central differences at z*."""
    _, res, P, z0 = _trial("table2_slow", "fig6", "ideal")
    assert not trial_is_symmetric(P, res.events, z0)
    lengths = _counted(monkeypatch)
    calls = P.calls
    fp = score_fixed_point(P, z0)
    assert P.calls - calls == 1 and len(lengths) == 1 and lengths[0] < 1.1 * P.period_guess
    assert fp.converged and np.array_equal(fp.linearization.z, z0)
    monkeypatch.setattr(score_point, "bounded_score", lambda *a, **k: None)
    calls = P.calls
    confirmed = score_fixed_point(P, z0)
    assert P.calls - calls == 2 and np.array_equal(confirmed.linearization.A, fp.linearization.A)
    assert np.array_equal(confirmed.z, fp.z)  # the same Newton step from the same DP(z0)
    r1 = confirmed.history[1]  # measured: |P(z1) - z1|
    dz = float(np.linalg.norm(fp.z - z0))
    assert r1 <= fp.history[1] and 2 * r1 / dz ** 2 < 0.1 * CURVATURE_MAX
    monkeypatch.undo()
    fd = find_fixed_point(P, z0, tol=1e-10)
    assert fd.converged and abs(_rho(fp.linearization.A) - _rho(fd.linearization.A)) <= SCORE_BOUND + FD_ERROR
    J = stride_jacobian(P, z0)  # the event times the rule reads: the traced stride's, ending at its strike
    assert len(J.times) == len(J.events) and all(np.diff(J.times) > 0) and J.times[-1] == J.crossing.period


@pytest.mark.parametrize("constant, value", [("EVENT_MARGIN", 1e9), ("CURVATURE_MAX", 1e6)])
def test_a_stride_outside_the_bounds_takes_the_confirming_rollout(constant, value, monkeypatch):
    """When the traced stride's events could change order within Newton's step (EVENT_MARGIN raised past
    the measured margins) or the curvature bound's next residual is above the contraction (CURVATURE_MAX
    raised), the score takes the rule with the confirming rollout: two rollouts of the map, its history
    (the measured residual at z1), and the same DP(z0)."""
    _, _, P, z0 = _trial("table2_slow", "fig6", "ideal")
    bounded = score_fixed_point(P, z0)
    monkeypatch.setattr(score_point, constant, value)
    calls = P.calls
    fp = score_fixed_point(P, z0)
    assert P.calls - calls == 2 and np.array_equal(fp.linearization.A, bounded.linearization.A)
    assert fp.history[0] == bounded.history[0] and fp.history[1] < bounded.history[1]
    assert fp.history[1] == float(np.linalg.norm(crossing(P, fp.z).z - fp.z))
