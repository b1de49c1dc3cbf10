"""The mode selection's screen (walktune.sim.screen): it only leaves out trial modes that are inconsistent,
so the selection is the same as without it.

Checked at every event of recorded rollouts (rough ground with mu 0.8, the `bench/terrain.py --friction 0.8
--corr 0.2 --seed 2` rollout and v0.81 there; flat ground with mu 0.4; rough ground without friction):
the screened selection against the unscreened one (mode, consistency, violation and guards, exactly), and
every trial mode the screen ruled out against its own evaluation (brute force: each one, and each slip
option of a skipped contact mode, evaluated and found inconsistent or not finite). And the fact the screen
rests on: a sliding constraint's release force does not depend on which other constraints slide; and, by
brute force over synthetic worlds of evaluations that share only what the plant's share
(walktune.testing.trial_world), the same selections for every candidate set, preference and budget.
"""
from __future__ import annotations

import functools
import math
from itertools import combinations

import numpy as np
import pytest

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.ground import parse_terrain
from walktune.plant.layout import AUX
from walktune.plant.mode import Mode
from walktune.sim import reset
from walktune.sim import screen as screen_mod
from walktune.sim.friction import friction_violation, slip_options
from walktune.plant.variant import Sliding
from walktune.sim.modes import Preference, violation
from walktune.testing.trial_world import TrialWorld

ROUGH = "rough:sigma=0.01,corr=0.2,seed=2"
_ALPHA = AUX.slice("alpha")


def _gains(name):
    return wt.Gains.from_yaml(resolve_gains_path(name))


def _inconsistent(evaluate, x, mode, cand, resolution, friction, stuck):
    """Whether trial `mode` is inconsistent at x by its own evaluation (or cannot be evaluated)."""
    _, aux = evaluate(x, mode)
    if not np.isfinite(aux).all():
        return True
    v = violation(mode, cand, aux, resolution)
    if math.isfinite(friction):
        v += friction_violation(mode, aux, friction, stuck)
    return v > 0.0


def _checked_rollout(biped, monkeypatch, gains, *, terrain, friction, duration=10.0):
    """Run a rollout whose every mode selection is made with and without the screen (they must agree), and
    whose every trial mode the screen rules out is evaluated and must be inconsistent; returns (result,
    counts)."""
    counts = {"events": 0, "screened": 0, "full": 0, "ruled_out": 0, "groups": 0}
    plain = reset.select_mode
    ruled: list[tuple[str, Mode]] = []
    real_out, real_group = screen_mod.ReleaseScreen.rules_out, screen_mod.ReleaseScreen.rules_out_group

    def rules_out(self, mode):
        out = real_out(self, mode)
        if out:
            ruled.append(("mode", mode))
        return out

    def rules_out_group(self, base, fric):
        out = real_group(self, base, fric)
        if out:
            ruled.append(("group", base))
        return out

    monkeypatch.setattr(screen_mod.ReleaseScreen, "rules_out", rules_out)
    monkeypatch.setattr(screen_mod.ReleaseScreen, "rules_out_group", rules_out_group)

    def counted(evaluate, key):
        def ev(x, mode):
            counts[key] += 1
            return evaluate(x, mode)
        return ev

    def both(evaluate, x, cand, fwd, **kw):
        want = plain(counted(evaluate, "full"), x, cand, fwd, **kw, screen=False)
        ruled.clear()
        got = plain(counted(evaluate, "screened"), x, cand, fwd, **kw)
        assert (got.mode, got.consistent, got.violation) == (want.mode, want.consistent, want.violation)
        assert np.array_equal(got.guards, want.guards)
        res, fr = kw["resolution"], kw["friction"]
        for kind, mode in ruled:
            if kind == "mode":
                _, stuck = evaluate(x, Mode(mode.act, mode.slide, mode.fwd))
                assert _inconsistent(evaluate, x, mode, cand, res, fr, stuck), (x.tolist(), mode)
                counts["ruled_out"] += 1
                continue
            _, base_aux = evaluate(x, mode)
            if not np.isfinite(base_aux).all():
                continue  # (the unscreened selection skips this contact mode too)
            options = slip_options(mode, base_aux) if math.isfinite(fr) else [mode]
            for m in options:
                assert _inconsistent(evaluate, x, m, cand, res, fr, base_aux), (x.tolist(), m)
            counts["groups"] += 1
        counts["events"] += 1
        return got

    monkeypatch.setattr(reset, "select_mode", both)
    res = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=duration, actuation="joints",
                      terrain=None if terrain is None else parse_terrain(terrain), friction=friction)
    monkeypatch.undo()
    return res, counts


@pytest.mark.parametrize("gains, terrain, friction, duration", [
    ("tuned_efficient", ROUGH, 0.8, 10.0),   # bench/terrain.py --friction 0.8 --corr 0.2 --seed 2
    ("v0.81", ROUGH, 0.8, 4.0),
    ("tuned_efficient", None, 0.4, 3.0),      # flat, slipping
    ("v0.81", ROUGH, math.inf, 4.0),          # no friction: the screen without slip signs
])
def test_the_screen_keeps_every_selection_and_rules_out_only_inconsistent_modes(biped, monkeypatch, gains, terrain,
                                                                                friction, duration):
    res, counts = _checked_rollout(biped, monkeypatch, _gains(gains), terrain=terrain, friction=friction,
                                   duration=duration)
    assert counts["events"] > 20
    # the screen did something to check, and saved evaluations
    assert counts["ruled_out"] + counts["groups"] > 10
    assert counts["screened"] < counts["full"]


def test_the_benchmark_rollout_is_the_same_with_and_without_the_screen(biped, monkeypatch):
    """Whole rollouts (bench/terrain.py's rough run with mu 0.8) with and without the screen: the same numbers."""
    gains, terrain = _gains("tuned_efficient"), parse_terrain(ROUGH)
    run = functools.partial(wt.simulate, biped, gains, wt.initial_state("fig4", biped), duration=10.0,
                            actuation="joints", terrain=terrain, friction=0.8)
    with_screen = run()
    monkeypatch.setattr(reset, "select_mode", functools.partial(reset.select_mode, screen=False))
    without = run()
    assert with_screen.status == without.status == "walking"
    for name in ("t", "q", "qdot", "u", "forces", "friction_force", "slip_velocity"):
        assert np.array_equal(getattr(with_screen, name), getattr(without, name)), name
    assert [(e.t, e.kind, e.detail) for e in with_screen.events] == [(e.t, e.kind, e.detail) for e in without.events]


def test_a_release_force_does_not_depend_on_the_other_sliding_constraints(biped, monkeypatch):
    """At the double-support events of the benchmark rollout, the release force alpha_j of a sliding
    constraint j in (act, slide, slip) is the same doubles for every sliding set of two or more that holds j
    (the 'qp' kernel), and the one-sliding 'qp1' kernel's within 1e-6 N of it: far inside RELEASE_MARGIN."""
    states = []
    plain = reset.select_mode

    def record(evaluate, x, cand, fwd, **kw):
        if bin(cand & 0b1111).count("1") >= 3:
            states.append((evaluate, x.copy(), cand, fwd))
        return plain(evaluate, x, cand, fwd, **kw)

    monkeypatch.setattr(reset, "select_mode", record)
    wt.simulate(biped, _gains("tuned_efficient"), wt.initial_state("fig4", biped), duration=3.0, actuation="joints",
                terrain=parse_terrain(ROUGH), friction=0.8)
    assert len(states) >= 2
    compared = 0
    for evaluate, x, cand, fwd in states[:2]:
        act = cand & 0b1111  # the feet's candidate points held (knees free)
        held = [i for i in range(4) if act >> i & 1]
        for slip in ((0, 0), (1, 0), (0, -1)):
            for j in held:
                single = evaluate(x, Mode(act, 1 << j, fwd, slip))[1][_ALPHA][j]
                multi = []
                for k in range(2, len(held) + 1):
                    for z in combinations(held, k):
                        if j in z:
                            multi.append(evaluate(x, Mode(act, sum(1 << i for i in z), fwd, slip))[1][_ALPHA][j])
                if not np.isfinite(multi).all() or not math.isfinite(single):
                    continue
                assert all(m == multi[0] for m in multi)
                assert abs(single - multi[0]) < 1e-6 < screen_mod.RELEASE_MARGIN
                compared += 1
    assert compared >= 6


@pytest.mark.parametrize("friction", [0.8, math.inf])
@pytest.mark.parametrize("prefer", list(Preference))
def test_the_screen_keeps_every_selection_in_synthetic_worlds(friction, prefer):
    """Brute force over many worlds of trial-mode evaluations (walktune.testing.trial_world: the release
    forces depend on the held set, the slip signs and the constraint alone, as in the plant; everything else
    on the whole mode): the screened selection is the unscreened one (mode, consistency, violation, guards)
    for random candidate sets, forward legs and sliding budgets, with fewer evaluations."""
    rng = np.random.default_rng(11)
    outcomes = {"consistent": 0, "inconsistent": 0}
    calls = {True: 0, False: 0}
    for seed in range(40):
        cand, fwd, max_sliding = int(rng.integers(1, 64)), int(rng.integers(0, 4)), int(rng.integers(1, 4))
        got = {}
        for screen in (True, False):
            world = TrialWorld(seed)
            got[screen] = reset.select_mode(world.evaluate, np.zeros(18), cand, fwd, sliding=True,
                                            max_sliding=max_sliding, prefer=prefer, resolution=Sliding.QP,
                                            friction=friction, screen=screen)
            calls[screen] += world.calls
        a, b = got[True], got[False]
        assert (a.mode, a.consistent, a.violation) == (b.mode, b.consistent, b.violation), (seed, cand, fwd)
        assert (a.guards is None and b.guards is None) or np.array_equal(a.guards, b.guards)
        outcomes["consistent" if b.consistent else "inconsistent"] += 1
    assert min(outcomes.values()) >= 5  # both kinds of selection were compared
    assert calls[True] < calls[False]
