"""The walking start of robustness episodes: on the settled gait, placed level on the terrain."""
from __future__ import annotations

import numpy as np
import pytest

import walktune
from walktune.config import resolve_gains_path
from walktune.ground.terrain import parse_terrain
from walktune.robustness.episodes import make_episodes, run_episodes, step_times
from walktune.robustness.start import SETTLE, NoGait, place_on, walking_start


@pytest.fixture(scope="module")
def biped():
    return walktune.Biped.default()


@pytest.fixture(scope="module")
def gains():
    return walktune.Gains.from_yaml(resolve_gains_path("v0.81"))


@pytest.fixture(scope="module")
def settled(biped, gains):
    """(the walking start of v0.81, a 35 s flat rollout from fig4: the settle walk and its continuation)."""
    q = walktune.initial_state("fig4", biped)
    return walking_start(gains=gains, initial="fig4"), walktune.simulate(biped, gains, q, duration=SETTLE + 15.0)


def _strikes(events, after=0.0):
    return [(e.t, e.q, e.qdot) for e in events if e.kind == "strike" and e.t > after]


def test_the_walking_start_walks_on_as_the_settled_gait(biped, gains, settled):
    """From the start state, the first ten strikes on flat ground are the settle walk's own next ten
    (the same times within 1e-5 s, the same post-impact states): the start is a state of that walk,
    20 s after the start from rest, where its steps repeat (each stride's strike state is within 1e-3
    of the one before: the gait, not the start-up)."""
    start, long = settled
    assert SETTLE - 2.0 < start.t < SETTLE and start.touching == (f"toe_{start.foot}", f"heel_{start.foot}")
    res = walktune.simulate(biped, gains, start.q, qdot0=start.qdot, duration=10.0, touching=start.touching)
    assert res.status == "walking"
    mine, theirs = _strikes(res.events)[:10], _strikes(long.events, after=start.t)[:10]
    assert len(mine) == len(theirs) == 10
    for (t1, q1, v1), (t2, q2, v2) in zip(mine, theirs):
        assert abs(start.t + t1 - t2) < 1e-5
        assert np.abs(q1[2:] - q2[2:]).max() < 1e-4 and np.abs(v1 - v2).max() < 1e-3
    # settled: stride to stride (same foot, two strikes apart) the post-impact state repeats
    states = [np.r_[q[2:], v] for _, q, v in theirs]
    assert max(np.abs(a - b).max() for a, b in zip(states, states[2:])) < 1e-3
    # and the next step is the other foot's: the step rule counts it from the start's foot
    steps, _ = step_times(biped, res.events, start.foot)
    assert len(steps) >= 10 and steps[0] == pytest.approx(mine[0][0])


def test_an_episode_from_the_walking_start_takes_the_gaits_steps(biped, gains, settled):
    """A flat-ground episode from the walking start reaches K = 10 at the settle walk's 10th step after
    the start (its time counted from the start), and from rest at its own 10th step from fig4."""
    start, long = settled
    walking, rest = (make_episodes(gains=gains, initial="fig4", episodes=1, max_steps=10, seed=0, start=s)[0]
                     for s in ("walking", "rest"))
    [w] = list(run_episodes([walking]))
    [r] = list(run_episodes([rest]))
    after, _ = step_times(biped, [e for e in long.events if e.t > start.t], start.foot)
    from_rest, _ = step_times(biped, long.events, None)
    assert (w.steps, w.fell, r.steps, r.fell) == (10, False, 10, False)
    assert w.t_end == pytest.approx(after[9] - start.t, abs=1e-5)
    assert r.t_end == pytest.approx(from_rest[9], abs=1e-5)


def test_on_rough_ground_the_start_stands_level_and_the_swing_foot_clears(biped, settled):
    """place_on moves the state along x only, to where the stance toe and heel have the same terrain
    height (checked with the terrain's own height function); simulate's shift along y then puts
    both exactly on the ground (gap 0 within 1e-9 m), the swing foot above it."""
    from walktune.sim.initial import settle_on_ground

    start, _ = settled
    other = "l" if start.foot == "r" else "r"
    for seed in range(5):
        terrain = parse_terrain(f"rough:sigma=0.01,corr=0.2,seed={seed}")
        q = place_on(start, terrain, biped)
        assert np.array_equal(q[1:], start.q[1:]) and 0.0 <= q[0] - start.q[0] < 50.0
        placed = settle_on_ground(biped, q, start.touching, terrain=terrain)
        pts = biped.points(placed)
        gaps = {k: float(terrain.gap(pts[k][0], pts[k][1])) for k in ("toe_r", "heel_r", "toe_l", "heel_l")}
        assert abs(gaps[start.touching[0]]) < 1e-9 and abs(gaps[start.touching[1]]) < 1e-9, gaps
        assert min(gaps[f"toe_{other}"], gaps[f"heel_{other}"]) > 5e-4, gaps
    # flat ground: the state itself
    assert np.array_equal(place_on(start, None, biped), start.q)
    assert np.array_equal(place_on(start, parse_terrain("flat"), biped), start.q)


def test_a_gait_that_falls_from_rest_has_no_walking_start(biped, capsys):
    """Table II in `joints` falls within 2 s of fig4 (docs/robustness.md): no walking start, said in
    one line by the command (exit 1), its episodes fail at 0 steps with that cause; --start rest runs."""
    from walktune.cli import main
    from walktune.robustness.episodes import walk

    table2 = walktune.Gains.from_yaml(resolve_gains_path("table2"))
    with pytest.raises(NoGait, match="no walking start: on flat ground from fig4 the gait did not walk 20 s"):
        walking_start(gains=table2, initial="fig4")
    [ep] = make_episodes(gains=table2, initial="fig4", episodes=1, max_steps=5, seed=0)
    r = walk(ep)
    assert (r.steps, r.fell, r.cause.startswith("no walking start")) == (0, True, True)
    assert main(["robustness", "--gains", "table2", "--episodes", "2", "--max-steps", "5", "--no-progress"]) == 1
    err = capsys.readouterr().err.strip()
    assert "no walking start" in err and "--start rest" in err and "\n" not in err
    assert main(["robustness", "--gains", "table2", "--episodes", "1", "--max-steps", "5", "--start", "rest",
                 "--no-progress", "--json"]) == 0


def test_start_must_be_walking_or_rest():
    with pytest.raises(ValueError, match="start = 'running'"):
        make_episodes(gains=None, initial="fig4", episodes=1, max_steps=1, seed=0, start="running")


def test_an_episode_starts_from_the_start_settled_on_its_pinned_kernels(gains, settled):
    """The cache of the settle walk is per set of pinned kernels: after a start was settled on this
    process's own kernels (the `settled` fixture, unpinned), an episode still gets the start its
    workers settle on the pinned kernels (the same seed, the same episodes with 1 or 2 workers)."""
    from walktune.robustness import start as start_module
    from walktune.robustness.episodes import episode_start

    [ep] = make_episodes(gains=gains, initial="fig4", episodes=1, max_steps=1, seed=0)
    after_unpinned = episode_start(ep)
    start_module._settled.cache_clear()
    fresh = episode_start(ep)
    assert np.array_equal(after_unpinned.q, fresh.q) and np.array_equal(after_unpinned.qdot, fresh.qdot)
