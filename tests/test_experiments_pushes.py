"""Experiment 3 (pushes): the push is applied when and as strongly as asked."""
from __future__ import annotations

import math

import numpy as np
import pytest

import walktune as wt
from walktune.experiments.gaits import GAITS
from walktune.experiments.pushes import PAPER_PUSH_TIMES, PushCase, fig4_cases, paper_cases, push_case_runs

FIG5 = np.array([0, 1.24, 1.5, 1.86, 1.86, 0, 1.23, 1.23, 0.0])


def test_paper_cases_are_the_six_pushes_of_fig11():
    cases = paper_cases()
    assert len(cases) == 6
    assert {(c.gait, c.t) for c in cases} == {(g, t) for g, t in PAPER_PUSH_TIMES.items()}
    assert PAPER_PUSH_TIMES == {"fast": 5.1, "normal": 4.0, "slow": 5.8}
    assert sorted(c.fx for c in cases) == [-200.0] * 3 + [200.0] * 3
    assert all(c.duration == 0.2 and abs(c.impulse) == pytest.approx(40.0) for c in cases)
    assert not any(c.variant for c in cases)
    checks = fig4_cases()
    assert [(c.gait, c.t, c.fx) for c in checks] == [("fast_fig4", 5.1, 200.0), ("fast_fig4", 5.1, -200.0),
                                                     ("slow_fig4", 5.8, 200.0), ("slow_fig4", 5.8, -200.0)]
    assert all(c.variant for c in checks)
    assert GAITS["slow_fig4"].initial == GAITS["fast_fig4"].initial == "fig4"
    push = cases[0].push()
    assert (push.t_start, push.duration, push.fx, push.fy) == (5.1, 0.2, 200.0, 0.0)


@pytest.mark.parametrize("mode", ["ideal", "joints"])
def test_push_changes_the_horizontal_momentum_by_its_impulse_in_the_right_window(biped, table2, mode):
    """In flight (launched upwards, no contact) only the push acts along x: the
    generalized momentum of x, (M qdot)[0] = total horizontal momentum, is 0
    before the push, grows at fx N/s while it acts and stays at fx * duration after."""
    case = PushCase("normal", 0.10, 200.0, 0.08)
    qdot0 = np.zeros(9)
    qdot0[1] = 3.0  # upwards: the feet leave the ground at once
    res = wt.simulate(biped, table2, FIG5, qdot0=qdot0, duration=0.35, actuation=mode, pushes=(case.push(),))
    assert not res.fell, res.reason  # 'stalled': no steps in a flight, which is fine here
    assert not any(e.kind in ("strike", "touchdown") for e in res.events)  # a flight, no ground contact
    p = np.array([(biped.mass_matrix(q) @ qd)[0] for q, qd in zip(res.q, res.qdot)])
    t = res.t
    before, after = t <= case.t - 1e-9, t >= case.t + case.duration + 1e-9
    during = (t > case.t + 1e-9) & (t < case.t + case.duration - 1e-9)
    assert before.sum() > 10 and after.sum() > 10 and during.sum() > 10
    np.testing.assert_allclose(p[before], 0.0, atol=1e-6)
    np.testing.assert_allclose(p[after], case.impulse, rtol=1e-6)
    np.testing.assert_allclose(p[during], case.fx * (t[during] - case.t), rtol=1e-6, atol=1e-6)


def test_pushed_run_equals_its_reference_until_the_push(tmp_path):
    """push_case_runs: reference and pushed runs of the same gait agree up to
    the push and differ after it; forward and backward pushes move the torso
    the opposite ways."""
    cases = [PushCase("normal", 0.6, 200.0, 0.2), PushCase("normal", 0.6, -200.0, 0.2)]
    res = push_case_runs(cases, ["ideal"], sim_duration=1.2, window=0.4, workers=1, keep="full")
    ref = res.references[("normal", "ideal")]
    assert ref.walked
    fwd, bwd = res.runs
    assert fwd.case.fx > 0 > bwd.case.fx
    for run in (fwd, bwd):
        s = run.summary
        k = int(np.searchsorted(s.t, 0.6 - 1e-9))
        np.testing.assert_allclose(s.q[:k], ref.q[:k], atol=1e-12)
        assert np.abs(s.q[-1] - ref.q[-1]).max() > 1e-3
    j = int(np.searchsorted(ref.t, 0.8))
    assert fwd.summary.qdot[j, 0] > ref.qdot[j, 0] > bwd.summary.qdot[j, 0]
    assert res.recovered("ideal")[1] == 2 and res.recovered("ideal", variants=True) == (0, 0)


def test_push_case_runs_rejects_bad_cases():
    with pytest.raises(ValueError, match="unknown gait"):
        push_case_runs([PushCase("nope", 1.0, 200.0)], ["ideal"], 2.0, 1.0)
    with pytest.raises(ValueError, match="outside the run"):
        push_case_runs([PushCase("normal", 3.0, 200.0)], ["ideal"], 2.0, 1.0)
    with pytest.raises(ValueError, match="window"):
        push_case_runs([PushCase("normal", 1.0, 200.0)], ["ideal"], 2.0, 0.0)
    assert set(GAITS) >= set(PAPER_PUSH_TIMES)
    assert math.isclose(PushCase("fast", 5.1, -200.0).impulse, -40.0)
