"""The report's definitions: stride spread, recovered, stable (on hand-made events)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from walktune.stability.criteria import (
    PERIODIC_SPREAD,
    REFERENCE_FACTOR,
    is_stable,
    recovery,
    right_heel_strikes,
    stride_spread,
)
from walktune.batch.runner import RolloutSummary
from walktune.sim.result import Event


def strike(t, detail="heel_r", state=None):
    q = np.zeros(9)
    qd = np.zeros(9)
    if state is not None:
        q[1:], qd[:] = state[:8], state[8:]
    q[0] = t  # x grows along the walk: never part of the spread
    return Event(t, "strike", detail, q, qd)


def walk(events):
    """The right heel strikes `events` with a left heel landing 0.5 s after each (a walk: each right heel
    strike is then a landing, `walktune.sim.landings`, not a re-strike of a heel already down)."""
    lefts = [strike(e.t + 0.5, "heel_l") for e in events if e.kind == "strike" and "heel_r" in e.detail]
    return sorted([*events, *lefts], key=lambda e: e.t)


def summary(events, status="walking"):
    return RolloutSummary("test", status, "", 20.0, {}, tuple(walk(events)))


def test_stride_spread_is_the_mean_change_between_right_heel_strikes():
    periodic = walk([strike(t) for t in np.arange(0.0, 10.0, 1.0)])
    assert stride_spread(periodic, 0, 10) == 0.0
    drift = walk([strike(t, state=np.r_[0.1 * i, np.zeros(16)]) for i, t in enumerate(np.arange(0.0, 5.0, 1.0))])
    assert stride_spread(drift) == pytest.approx(0.1)
    # left strikes, touch-downs of other points and strikes outside the window do not count
    mixed = drift + [strike(t + 0.5, "heel_l", state=np.ones(17)) for t in range(5)]
    mixed += [Event(7.0, "touchdown", "heel_r", np.ones(9), np.ones(9))]
    assert stride_spread(mixed) == pytest.approx(0.1)
    assert len(right_heel_strikes(mixed, 1.0, 3.0)) == 3
    assert stride_spread(mixed, 1.0, 3.0) == pytest.approx(0.1)
    assert math.isnan(stride_spread(mixed, 1.0, 2.0))  # fewer than 3 strikes
    flat = walk([strike(t, "toe_r,heel_r") for t in range(4)])  # a flat-foot landing is a heel strike too
    assert stride_spread(flat) == 0.0


def test_recovery_compares_the_last_window_with_the_unpushed_run():
    ref = summary([strike(t) for t in range(21)])
    settled = summary([strike(t, state=np.r_[np.exp(-t), np.zeros(16)]) for t in range(21)])
    r = recovery(settled, ref, 15.0, 20.0)
    assert r.recovered and r.reason == "" and r.threshold == PERIODIC_SPREAD and r.spread < 1e-6
    # another periodic gait than before the push still counts
    other = summary([strike(t, state=np.r_[0.3, np.zeros(16)] if t > 8 else None) for t in range(21)])
    assert recovery(other, ref, 15.0, 20.0).recovered
    # a gait still wandering at the end does not
    wandering = summary([strike(t, state=np.r_[0.2 * (t % 2), np.zeros(16)]) for t in range(21)])
    r = recovery(wandering, ref, 15.0, 20.0)
    assert not r.recovered and "not periodic" in r.reason and r.spread == pytest.approx(0.2)
    # a fall never counts, however periodic before it
    fell = RolloutSummary("test", "fell", "torso too low", 12.0, {}, tuple(walk([strike(t) for t in range(12)])))
    r = recovery(fell, ref, 15.0, 20.0)
    assert not r.recovered and r.reason.startswith("fell")
    # no strikes in the window
    assert not recovery(summary([strike(t) for t in range(10)]), ref, 15.0, 20.0).recovered


def test_recovery_threshold_follows_a_noisy_reference():
    noisy = [strike(t, state=np.r_[0.04 * (t % 2), np.zeros(16)]) for t in range(21)]  # spread 0.04
    pushed = [strike(t, state=np.r_[0.1 * (t % 2), np.zeros(16)]) for t in range(21)]  # spread 0.1
    r = recovery(summary(pushed), summary(noisy), 15.0, 20.0)
    assert r.threshold == pytest.approx(REFERENCE_FACTOR * 0.04)
    assert r.recovered == (0.1 <= REFERENCE_FACTOR * 0.04)


def test_is_stable():
    assert is_stable(summary([strike(t) for t in range(11)]), 5.0, 10.0)
    assert not is_stable(summary([strike(t) for t in range(11)], status="stalled"), 5.0, 10.0)
    assert not is_stable(summary([strike(t, state=np.r_[t % 2, np.zeros(16)]) for t in range(11)]), 5.0, 10.0)
