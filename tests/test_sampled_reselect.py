"""The sampled controller's contact trigger at once (`Sampling.contact_trigger` 0, no delay): the mode
after an event is selected again under the triggered sample's torques (`Switching.reselect`,
`Rollout._triggered_sample`).

Without it, an arrival that the plastic impact of eq. (5) leaves at rest on the ground, and that the
mode selected under the torques held from before the event does not hold, stays free under the
triggered sample's torques that press it down: since arriving points are moved onto the ground
(`walktune.sim.surface`) it re-strikes only once it is 1e-9 m (the event threshold) deep, microseconds
later, and tuned_efficient at 1 kHz chattered at 2.45 s (a heel strike, the same heel again 5 us later,
then a knee stop and a toe strike alternating); docs/robot.md's convergence table stopped reproducing.
"""
from __future__ import annotations

import dataclasses

import pytest

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.robot import Sampling, load_robot

#: (gains, start, s): each past the chatter the regression showed (tuned_efficient at 2.45 s, Table II at 5.71 s)
CASES = (("tuned_efficient", "fig4", 3.0), ("table2", "fig5", 6.0))


def _converging(rate: float):
    """docs/robot.md's recommended settings (the paper's actuators, as bench/robot_sampling.py): the
    contact trigger at once, the least force min(10 N, 1e4 N/s / rate), the release rate
    min(1 cm/s, 10 m/s^2 / rate)."""
    paper = load_robot("paper")
    return dataclasses.replace(paper, name=f"{rate:g} Hz",
                               sampling=Sampling(rate=rate, min_force_rate=1e4, contact_trigger=0.0),
                               sensors=dataclasses.replace(paper.sensors, release_accel=10.0))


@pytest.mark.parametrize("gains_name, start, duration", CASES)
def test_the_sampled_controller_at_1khz_with_the_trigger_walks_near_the_continuous_speed(biped, gains_name,
                                                                                         start, duration):
    """tuned_efficient from fig4 (3 s) and Table II from fig5 (6 s) at 1 kHz walk without chattering,
    their speed over the metrics window within 1 % of the continuous controller's (a zero-order hold's
    first-order error; measured 0.33 % and 0.18 %; before the reselection both chattered, 9.7 % and
    14 % slow)."""
    gains = wt.Gains.from_yaml(resolve_gains_path(gains_name))
    x0 = wt.initial_state(start)
    continuous = wt.simulate(biped, gains, x0, duration=duration)
    sampled = wt.simulate(biped, gains, x0, duration=duration, robot=_converging(1000.0))
    m, ref = sampled.metrics, continuous.metrics
    assert ref.status == "walking"
    assert m.status == "walking", (m.status, m.t_end, m.events)
    assert m.t_end == pytest.approx(duration)
    assert abs(m.speed / ref.speed - 1) < 0.01, (m.speed, ref.speed)


def test_a_mode_that_never_stands_under_its_own_torques_ends_as_chattering(biped):
    """Exact switches (no gap, no release rate: no hysteresis) at 1 kHz, Table II from fig4: at a heel
    strike the mode holding the heel and the mode without it are each chosen under the torques computed
    for the other, at one instant; the reselection stops at the chattering budget and the rollout says
    so (a result, not an endless loop), every event of that run at the same time and state. (From fig4
    it chatters at 4.32 s with the held flow's Dormand-Prince and Bogacki-Shampine steps alike, at rtol
    1e-5, 1e-6 and 1e-7; from fig5, the case before the held flow's steps changed, whether it reaches such
    a strike at 5.7 s or walks on turns on 1e-9-level differences of the state at 2.63 s.)"""
    paper = load_robot("paper")
    robot = dataclasses.replace(paper, name="exact", sampling=Sampling(rate=1000.0, min_force_rate=1e4,
                                                                       contact_trigger=0.0),
                                sensors=dataclasses.replace(paper.sensors, contact_gap=0.0, release_rate=0.0))
    gains = wt.Gains.from_yaml(resolve_gains_path("table2"))
    r = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=10.0, robot=robot)
    assert r.metrics.status == "chattering", r.metrics.status
    last = [e for e in r.events if e.t == r.events[-1].t]
    assert len(last) > 20, [(e.t, e.kind, e.detail) for e in r.events[-5:]]
    kinds = {e.kind for e in last[1:]}
    assert kinds <= {"liftoff", "mode"}, kinds  # no impact among them: the state is kept
    for e in last[1:]:
        assert (e.q == last[0].q).all() and (e.qdot == last[0].qdot).all()
