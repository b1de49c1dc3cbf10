"""A rollout read step by step (`walktune.robustness.precursors`): robot_v0.81 under human_scale on flat ground
from fig4 against the headroom of the whole walk, the leg states, model.md's foot geometry by hand and the
landings' own states; and an episode walked with its rollouts kept against `walk`."""
from __future__ import annotations

import functools
import math

import numpy as np

import walktune
from walktune.config import resolve_gains_path
from walktune.robot import load_robot
from walktune.robot.headroom import headroom
from walktune.robustness.episodes import make_episodes, walk
from walktune.robustness.precursors import CLEARANCE_MARGIN, step_rows, walk_recorded


@functools.lru_cache(maxsize=1)
def _walk10():
    """(biped, robot, 10 s rollout of robot_v0.81 under human_scale from fig4, its step rows)."""
    biped = walktune.Biped.default()
    robot = load_robot("human_scale")
    gains = walktune.Gains.from_yaml(resolve_gains_path("robot_v0.81"))
    res = walktune.simulate(biped, gains, walktune.initial_state("fig4", biped), duration=10.0, robot=robot)
    assert res.status == "walking"
    return biped, robot, res, step_rows(res, biped=biped, robot=robot)


def test_hip_time_at_limit_over_the_steps_is_the_walks():
    """The steps partition the samples from the first landing on: their hips' time at the limit adds up to
    `headroom`'s at_limit of both hips over that span (the stance and swing hips of a step are the two hips)."""
    _, robot, res, rows = _walk10()
    assert len(rows) >= 8
    whole = headroom(res.t, res.qdot, res.u, robot=robot, t_from=rows[0].t)
    total = sum(r.stance_hip_at_limit + r.swing_hip_at_limit for r in rows)
    assert whole.at_limit[0] + whole.at_limit[3] > 0.1          # this gait's hips do saturate (docs/robustness.md)
    assert math.isclose(total, whole.at_limit[0] + whole.at_limit[3], rel_tol=1e-12, abs_tol=1e-12)
    knees_ankles = [whole.at_limit[c] for c in (1, 2, 4, 5)]
    assert all(r.knee_ankle_at_limit <= max(knees_ankles) + 1e-12 for r in rows)


def test_the_landing_foot_stands_and_the_step_times_add_up():
    """Each step's landing foot is on the ground (leg state 1 or 2) just after its landing, and the steps'
    durations fill the time from the first landing to the end."""
    _, _, res, rows = _walk10()
    side = {"r": 0, "l": 1}
    for r in rows:
        i = int(np.searchsorted(res.t, r.t + 0.05))
        assert res.leg_states[i, side[r.foot]] in (1, 2), r
    assert [a.foot for a in rows[1:]] == ["l" if b.foot == "r" else "r" for b in rows[:-1]]
    assert math.isclose(sum(r.duration for r in rows), res.t[-1] - rows[0].t, rel_tol=1e-12)


def test_step_lengths_are_the_landing_heels_advance():
    """Step lengths telescope to the heel travel between the first and the last landing, read from the
    landing events' own states (not the samples)."""
    biped, _, res, rows = _walk10()
    from walktune.sim.landings import foot_of, landings

    lands = landings(res.events)
    first, last = lands[0], lands[-1]
    x0 = biped.points(first.q)["heel_" + str(foot_of(first))][0]
    x1 = biped.points(last.q)["heel_" + str(foot_of(last))][0]
    assert math.isnan(rows[0].step_length)
    assert math.isclose(sum(r.step_length for r in rows[1:]), x1 - x0, abs_tol=1e-9)
    assert all(0.3 < r.step_length < 1.0 for r in rows[1:])


def _toe_by_hand(q: np.ndarray, side: str) -> np.ndarray:
    """(N, 2) m: the toe of docs' model.md (Table I: L = 1.8 m), from the sampled angles."""
    L = 1.8
    l1, l2, l3, l4 = 0.288 * L, 0.245 * L, 0.246 * L, 0.152 * L
    h, a = 0.039 * L, 0.75 * l4
    th1, th2, th3 = (q[:, 3], q[:, 4], q[:, 5]) if side == "r" else (q[:, 6], q[:, 7], q[:, 8])
    hip = q[:, :2] - 0.626 * l1 * np.stack([np.cos(q[:, 2]), np.sin(q[:, 2])], 1)
    ankle = hip - l2 * np.stack([np.cos(th1), np.sin(th1)], 1) - l3 * np.stack([np.cos(th2), np.sin(th2)], 1)
    return ankle + np.stack([np.cos(th3) * a + np.sin(th3) * h, np.sin(th3) * a - np.cos(th3) * h], 1)


def test_clearance_is_the_swing_toes_least_height_by_hand():
    """On flat ground the clearance is the least y of model.md's toe over the swing's travel (samples in leg
    state 3-4, toe x beyond CLEARANCE_MARGIN of the swing's start and short of its farthest x)."""
    _, _, res, rows = _walk10()
    checked = 0
    for k, r in enumerate(rows):
        end = rows[k + 1].t if k + 1 < len(rows) else math.inf
        other = "l" if r.foot == "r" else "r"
        col = 0 if other == "r" else 1
        sel = (res.t >= r.t) & (res.t < end) & np.isin(res.leg_states[:, col], (3, 4))
        toe = _toe_by_hand(res.q[sel], other)
        travel = (toe[:, 0] > toe[0, 0] + CLEARANCE_MARGIN) & (toe[:, 0] < toe[:, 0].max() - CLEARANCE_MARGIN) \
            if len(toe) else np.zeros(0, bool)
        if not travel.any():
            assert math.isnan(r.clearance)
            continue
        assert math.isclose(r.clearance, toe[travel, 1].min(), abs_tol=1e-9)
        assert 0.0 < r.clearance < 0.1
        checked += 1
    assert checked >= len(rows) - 2


def test_walk_recorded_walks_the_episode_of_walk():
    """The same episode walked by `walk` and by `walk_recorded` ends the same, and the kept chain is its
    rollouts, the first from episode time 0."""
    gains = walktune.Gains.from_yaml(resolve_gains_path("robot_v0.81"))
    (ep,) = make_episodes(gains=gains, initial="fig4", episodes=1, max_steps=4, seed=7, robot="human_scale")
    result, kept = walk_recorded(ep)
    assert result == walk(ep)
    assert result.steps == 4 and not result.fell
    assert len(kept) == result.rollouts and kept[0][0] == 0.0
