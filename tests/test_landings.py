"""Landings (`walktune.sim.landings`): a bouncing heel's re-strike is not a landing, so the stride section, its
period and stride_spread take one landing per stride; a gait without a re-strike keeps every strike."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import walktune as wt
from walktune.sim.landings import foot_of, landings, restrikes
from walktune.stability.analysis import analyze
from walktune.stability.criteria import right_heel_strikes, stride_spread
from walktune.stability.return_map import strikes_of


def _strike(t, detail, state=0.0):
    return SimpleNamespace(t=t, kind="strike", detail=detail, q=np.full(9, state), qdot=np.full(9, state))


def _other(t, kind, detail):
    return SimpleNamespace(t=t, kind=kind, detail=detail, q=np.zeros(9), qdot=np.zeros(9))


def _bouncing(step=0.6, bounce=0.015, steps=8):
    """A synthetic event list like robot_v0.81's under human_scale: each landing's heel lifts off, the trailing
    foot's toe drops back (a toe strike) and the heel strikes again `bounce` s after the landing; the right
    leg's landings carry state 1.0 and its re-strikes state 5.0 (the left: 2.0 and 7.0)."""
    ev = []
    for k in range(steps):
        side = "r" if k % 2 == 0 else "l"
        other = "l" if side == "r" else "r"
        land, re = (1.0, 5.0) if side == "r" else (2.0, 7.0)
        t = k * step
        ev += [_strike(t, f"heel_{side}", land), _other(t + 0.005, "liftoff", f"heel_{side}"),
               _strike(t + bounce - 1e-4, f"toe_{other}", 9.0), _strike(t + bounce, f"heel_{side}", re),
               _other(t + 0.1, "touchdown", f"toe_{side}"), _other(t + 0.3, "liftoff", f"toe_{other}")]
    return ev


def test_foot_of_names_the_landing_foot():
    assert foot_of(_strike(0, "heel_r")) == "r"
    assert foot_of(_strike(0, "toe_l,heel_l")) == "l"
    assert foot_of(_strike(0, "toe_l")) is None          # a toe strike is not a heel landing
    assert foot_of(_other(0, "knee_stop", "knee_r")) is None


def test_a_bouncing_heel_gives_one_landing_per_step():
    ev = _bouncing(step=0.6, bounce=0.015, steps=8)
    all_r = [e for e in ev if e.kind == "strike" and "heel_r" in e.detail]
    assert len(all_r) == 8                     # the old rule: every right heel strike, bounces included
    hits = strikes_of(ev, "r")
    assert [e.t for e in hits] == pytest.approx([0.0, 1.2, 2.4, 3.6])
    # the stride time from the last two: 2 x the step period (the old rule's was the 15 ms bounce)
    assert hits[-1].t - hits[-2].t == pytest.approx(2 * 0.6)
    assert all_r[-1].t - all_r[-2].t == pytest.approx(0.015)
    assert [e.t for e in landings(ev)] == pytest.approx([0.6 * k for k in range(8)])
    assert {e.q[0] for e in landings(ev, "l")} == {2.0}
    assert [e.t for e in restrikes(ev)] == pytest.approx([0.6 * k + 0.015 for k in range(8)])


def test_a_rollout_from_the_section_skips_that_strikes_bounce():
    """A rollout that starts right after a right heel strike sees that landing's re-strike first: with
    start='r' it is not the next landing."""
    ev = [e for e in _bouncing(steps=4) if e.t > 0.0]      # the section's own strike is not an event
    assert ev[0].kind == "liftoff" and strikes_of(ev, "r")[0].t == pytest.approx(0.015)  # unknown start
    assert strikes_of(ev, "r", start="r")[0].t == pytest.approx(1.2)
    assert strikes_of(ev, "l", start="r")[0].t == pytest.approx(0.6)


def test_stride_spread_compares_landings_not_bounces():
    """The right leg's landings all carry the same state: spread 0; the old rule (landing vs bounce, state 1 vs
    5 in 18 numbers, 17 of which the spread compares) would give |4| x sqrt(17)."""
    ev = _bouncing(steps=8)
    assert [e.t for e in right_heel_strikes(ev)] == pytest.approx([0.0, 1.2, 2.4, 3.6])
    assert stride_spread(ev) == 0.0
    old = np.array([np.r_[e.q[1:], e.qdot] for e in ev if e.kind == "strike" and "heel_r" in e.detail])
    assert np.mean(np.linalg.norm(np.diff(old, axis=0), axis=1)) == pytest.approx(4 * math.sqrt(17))
    # the window is cut after the rule: a window that opens between a landing and its bounce
    assert [e.t for e in right_heel_strikes(ev, 0.01, 3.7)] == pytest.approx([1.2, 2.4, 3.6])


def test_bad_side_is_a_clear_error():
    with pytest.raises(ValueError, match="side = 'x'"):
        landings([], "x")


@pytest.fixture(scope="module")
def table2_run(biped, table2):
    return wt.simulate(biped, table2, wt.initial_state("fig4"), duration=10.0, actuation="ideal")


def test_a_gait_without_a_restrike_keeps_every_strike(table2_run):
    """Table II in ideal from fig4 (the paper's gait; its heel strikes alternate between the feet, the toe
    strikes of the start aside): the landings are all its heel strikes, and strikes_of / right_heel_strikes
    give the old rule's lists (every heel_r strike)."""
    ev = table2_run.events
    heels = [e for e in ev if e.kind == "strike" and "heel" in e.detail]
    assert len(heels) >= 10 and restrikes(ev) == []
    assert landings(ev) == heels
    old_r = [e for e in ev if e.kind == "strike" and "heel_r" in e.detail.split(",")]
    assert strikes_of(ev, "r") == old_r and right_heel_strikes(ev) == old_r
    # and in a rollout that starts at one of them (the return map's start='r')
    t0 = old_r[2].t
    after = [e for e in ev if e.t > t0 + 1e-9]
    assert strikes_of(after, "r", start="r") == [e for e in old_r if e.t > t0 + 1e-9]


def test_the_metrics_of_a_gait_without_a_restrike_are_the_old_rules(table2_run):
    """step_period and stride_spread of the Table II run, recomputed by the old rule (all strikes in the window,
    successive heel strikes of a leg) from its events: equal."""
    from walktune.sim.metrics import window

    m = table2_run.metrics
    a, b = window(10.0)
    ws = [e for e in table2_run.events if e.kind == "strike" and a <= e.t <= b]
    assert m.step_period == np.mean(np.diff([e.t for e in ws]))
    diffs = []
    for side in ("_r", "_l"):
        S = np.array([np.r_[e.q[1:], e.qdot] for e in ws if "heel" + side in e.detail])
        diffs += list(np.linalg.norm(np.diff(S, axis=0), axis=1))
    assert m.stride_spread == np.mean(diffs)


@pytest.fixture(scope="module")
def robot_gait():
    from walktune.config import resolve_gains_path
    from walktune.robot import load_robot

    return wt.Gains.from_yaml(resolve_gains_path("robot_v0.81")), load_robot("human_scale")


def test_the_robot_gaits_bounce_is_left_out(biped, robot_gait):
    """robot_v0.81 under human_scale from fig4 (its heels strike twice at each landing, about 15 ms apart): the
    old rule's right heel strikes come in pairs; the landings alternate between the feet, a right stride lasts
    two steps, and stride_spread over them is small (a limit cycle; the old rule's was 4.2)."""
    gains, robot = robot_gait
    res = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=10.0, robot=robot)
    assert res.metrics.status == "walking"
    ev = res.events
    old_r = [e for e in ev if e.kind == "strike" and "heel_r" in e.detail.split(",")]
    gaps = np.diff([e.t for e in old_r])
    assert gaps.min() < 0.05                               # the bounce: the old rule's "stride"
    land = landings(ev)
    assert len(restrikes(ev)) >= len(land) - 3                # about every landing bounces
    r = strikes_of(ev, "r")
    steps = np.diff([e.t for e in land[2:]])
    strides = np.diff([e.t for e in r[1:]])
    assert steps.min() > 0.3                                  # no bounce among the steps
    # measured: each stride within 5.7e-3 of two mean steps, step_period within 1.9e-3 of the last half's
    # mean step (the steps still settle: 0.88 to 0.93 s); 2 % is 3.5 times that, and a bounce or a one-step
    # "stride" is 50 % off
    assert strides == pytest.approx(2 * np.mean(steps), rel=0.02)
    m = res.metrics
    assert m.step_period == pytest.approx(np.mean(steps[-len(steps) // 2:]), rel=0.02)
    assert m.stride_spread < 0.1


def test_the_robot_gaits_return_map_crosses_at_the_next_landing(biped, robot_gait):
    """The return map of robot_v0.81 under human_scale (`prepare`: 12 s of warm-up from fig4): its period guess
    is the stride (two steps: 2 x the walk's step_period), not the 15 ms bounce, and one application of P from
    the warm-up's last right landing reaches the next one a stride later, nearly where it started (a limit
    cycle), its step_time half the stride."""
    from walktune.stability.analysis import prepare

    gains, robot = robot_gait
    P, z0 = prepare(biped, gains, wt.initial_state("fig4"), actuation="joints", robot=robot)
    assert P is not None, z0
    step = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=10.0, robot=robot).metrics.step_period
    assert P.period_guess == pytest.approx(2 * step, rel=0.02)
    c = P(z0)
    assert c.ok, c.reason
    assert c.period == pytest.approx(P.period_guess, rel=0.01)
    assert c.indicators["step_time"] == pytest.approx(0.5 * c.period, rel=0.1)
    assert np.linalg.norm(c.z - z0) < 1e-2 * np.linalg.norm(z0)


@pytest.mark.slow  # about 10 s: a 10 s walk, its stability score and the finite-difference analysis
def test_the_robot_gaits_study_scores_find_its_fixed_point(biped, robot_gait):
    """A study's floquet_max of robot_v0.81 under human_scale (`stability_scores` from one 10 s walk, its
    last right landing seeding Newton) is the analysis's (central differences), not the penalty of a gait without a fixed
    point (the old rule's period guess, the 15 ms bounce, found none)."""
    from walktune.stability.scores import FLOQUET_PENALTY, stability_scores

    gains, robot = robot_gait
    res = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=10.0, robot=robot)
    out = stability_scores(biped, gains, res, actuation="joints", slope=0.0, names=["floquet_max"], robot=robot)
    assert out["floquet_max"] < FLOQUET_PENALTY
    # against the central differences of the return map (`walktune stability --method fd`), not a pinned
    # number: measured 2e-7 apart (0.2546035 and 0.2546037)
    fd = analyze(biped, gains, wt.initial_state("fig4", biped), actuation="joints", parts=("floquet",), method="fd",
                 robot=robot)
    assert out["floquet_max"] == pytest.approx(fd.floquet_max, abs=1e-5)


@pytest.mark.slow
def test_the_robot_gaits_step_and_stride_sections_agree(biped, robot_gait):
    """robot_v0.81 under human_scale is left-right symmetric: the stride map is the step map applied twice, so
    the stride section's floquet_max is the square of the step section's and its period twice the step's."""
    from walktune.stability.analysis import analyze

    gains, robot = robot_gait
    kw = dict(actuation="joints", parts=("floquet",), robot=robot)
    stride = analyze(biped, gains, wt.initial_state("fig4"), section="stride", **kw)
    step = analyze(biped, gains, wt.initial_state("fig4"), section="step", **kw)
    assert stride.status == step.status == "ok"
    assert stride.period == pytest.approx(2 * step.period, rel=1e-3)
    assert stride.floquet_max == pytest.approx(step.floquet_max ** 2, rel=1e-3)


def _steps_check(res):
    """The `steps` metric of a 10 s walk against two independent counts: its heel landings (`landings`: the
    alternation of the heels alone, no positions), at the same times, and the duration over the measured
    step period (to within one step: the walk's start)."""
    from walktune.sim.landings import step_times

    m = res.metrics
    land = landings([e for e in res.events if e.kind == "strike"])
    assert m.status == "walking" and m.steps == len(land), (m.steps, len(land))
    assert step_times(wt.Biped.default(), res.events, None)[0] == [e.t for e in land]
    assert abs(m.steps - 10.0 / m.step_period) <= 1.0, (m.steps, m.step_period)


@pytest.mark.parametrize("gains, actuation", [("table2", "ideal"), ("tuned_efficient", "joints")])
def test_steps_of_a_gait_without_a_restrike_are_its_landings(biped, gains, actuation):
    """Table II in ideal and tuned_efficient in joints from fig4: `steps` counts the landings (12 and 10 in
    10 s); the strikes of the start (the left toe settling) are not steps (the old count, every strike:
    14 and 13)."""
    from walktune.config import resolve_gains_path

    res = wt.simulate(biped, wt.Gains.from_yaml(resolve_gains_path(gains)), wt.initial_state("fig4"), duration=10.0,
                      actuation=actuation)
    _steps_check(res)
    strikes = [e for e in res.events if e.kind == "strike"]
    assert len(strikes) > res.metrics.steps and all("heel" not in e.detail for e in strikes
                                                    if e not in landings(strikes))


def test_steps_of_the_robot_gait_leave_its_bounces_out(biped, robot_gait):
    """robot_v0.81 under human_scale from fig4: each landing comes with a heel re-strike and two toe strikes
    of the trailing foot; `steps` counts the landings alone (11 in 10 s, about a quarter of the 44 strikes)."""
    gains, robot = robot_gait
    res = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=10.0, robot=robot)
    _steps_check(res)
    strikes = [e for e in res.events if e.kind == "strike"]
    assert len(strikes) >= 3 * res.metrics.steps and len(restrikes(strikes)) >= res.metrics.steps - 1
