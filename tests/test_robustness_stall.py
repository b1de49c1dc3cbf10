"""An episode that stands still is seen stalled within its chunk (`walktune.robustness.episodes.stall_of`): the
first stretch of more than MAX_STEP_PERIOD s without a step, against a brute-force scan of the same steps."""
from __future__ import annotations

import numpy as np
import pytest

from walktune.robustness.episodes import MAX_STEP_PERIOD, stall_of


def _scan(strikes, since, end, dt=1e-3):
    """The brute force: walk the chunk's time on a grid of dt and return (steps so far, the first time at which
    the last step is more than MAX_STEP_PERIOD s old), or None."""
    prev, taken = since, 0
    times = sorted(strikes)
    for t in np.arange(times[0] if since is None and times else (since if since is not None else end), end + dt, dt):
        while taken < len(times) and times[taken] <= t + 1e-12:
            prev, taken = times[taken], taken + 1
        if prev is not None and t - prev > MAX_STEP_PERIOD + dt:
            return taken, prev + MAX_STEP_PERIOD
    return None


@pytest.mark.parametrize("strikes, since, end", [
    ([1.0, 2.0, 3.0], 0.0, 4.0),            # walking: no stall
    ([1.0, 2.0, 6.5, 7.0], 0.0, 8.0),       # a 4.5 s step: stalled after 2 steps, at 5 s
    ([1.0, 2.0], 0.0, 70.0),                # stands still after its second step to the chunk's end
    ([], 10.0, 20.0),                       # no step in the whole chunk after a step at 10 s
    ([], None, 20.0),                       # from rest, before the first step: not a stall (the budget's)
    ([5.0, 6.0, 10.5], None, 11.0),         # from rest: the first step late is fine, then a 4.5 s gap
    ([100.5, 101.4], 99.8, 200.0),          # a later chunk: the last chunk's step carries over
])
def test_the_first_stall_is_the_brute_force_scans(strikes, since, end):
    got = stall_of(strikes, since=since, end=end)
    want = _scan(strikes, since, end)
    if want is None:
        assert got is None
    else:
        assert got is not None and got[0] == want[0] and got[1] == pytest.approx(want[1], abs=1e-12)


def test_a_step_of_exactly_the_period_is_not_a_stall():
    assert stall_of([MAX_STEP_PERIOD], since=0.0, end=MAX_STEP_PERIOD) is None
    assert stall_of([], since=0.0, end=MAX_STEP_PERIOD) is None
    assert stall_of([], since=0.0, end=MAX_STEP_PERIOD + 1e-9) == (0, MAX_STEP_PERIOD)


@pytest.mark.slow  # one episode of about 30 s under the robot profile: 6-8 s here
def test_a_robot_that_stands_still_is_stalled_where_it_stopped():
    """robot_v0.81 under human_scale on rough ground (seed 7, episode 6) stops stepping in double support and
    stands: the episode ends stalled MAX_STEP_PERIOD s after its last step (before: it stood to its 100 s chunk's
    end and was counted a fall of the torso 1.1 s into the next chunk). Checked on the rollout itself: from the
    stall's time to the chunk's end (over a minute) the hip moves under 1 cm."""
    import walktune as wt
    from walktune.config import resolve_gains_path
    from walktune.robustness.episodes import make_episodes, walk

    g = wt.Gains.from_yaml(resolve_gains_path("robot_v0.81"))
    ep = make_episodes(gains=g, initial="fig4", episodes=1, first=6, max_steps=300, seed=7,
                       terrain="rough:sigma=0.01,corr=0.2", robot="human_scale")[0]
    kept: list = []
    res = walk(ep, keep=kept)
    assert res.fell and res.cause == f"stalled: no step in {MAX_STEP_PERIOD:g} s", res
    t0, roll = kept[-1]
    t_stop = res.t_end - t0
    later = roll.t > t_stop
    assert roll.t[later][-1] - t_stop > 60.0  # the chunk went on standing for a minute
    assert np.ptp(roll.q[later, 0]) < 0.01  # the hip stays where it stood (a step moves it about 0.7 m)
