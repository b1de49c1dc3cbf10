"""Experiment 4 (model uncertainty): seeded, reproducible, symmetric, positive-definite draws."""
from __future__ import annotations

import math

import numpy as np
import pytest

from walktune.experiments.gaits import initial_q
from walktune.batch.runner import ModelDraw
from walktune.experiments.uncertainty import (
    PD_FLOOR,
    START_WINDOW,
    draw_models,
    run_uncertainty,
    trial_seed,
)

FIG4 = initial_q("fig4")


def test_trial_seeds_are_deterministic_and_distinct():
    seeds = [trial_seed(0, i, k) for i in range(50) for k in range(3)]
    assert seeds == [trial_seed(0, i, k) for i in range(50) for k in range(3)]
    assert len(set(seeds)) == len(seeds)
    assert trial_seed(1, 0) != trial_seed(0, 0)


def test_a_draw_is_reproducible_symmetric_and_has_the_asked_spread():
    a, b = ModelDraw(0.1, 123).model(), ModelDraw(0.1, 123).model()
    np.testing.assert_array_equal(a.M_scale, b.M_scale)
    np.testing.assert_array_equal(a.A_scale, b.A_scale)
    np.testing.assert_array_equal(a.M_scale, a.M_scale.T)
    c = ModelDraw(0.1, 124).model()
    assert not np.array_equal(a.M_scale, c.M_scale)
    # n = multiplier - 1 ~ N(0, 0.1^2): pool 200 draws' independent entries
    n1 = np.concatenate([ModelDraw(0.1, s).model().M_scale[np.triu_indices(9)] - 1 for s in range(200)])
    n2 = np.concatenate([ModelDraw(0.1, s).model().A_scale.ravel() - 1 for s in range(200)])
    for n in (n1, n2):
        assert abs(n.mean()) < 0.005 and n.std() == pytest.approx(0.1, rel=0.03)


def test_draws_are_positive_definite_along_the_given_configurations(biped):
    rng = np.random.default_rng(0)
    qs = FIG4 + rng.normal(0, 0.2, (40, 9)) * np.r_[0, 0, np.ones(7)]
    Ms = np.array([biped.mass_matrix(q) for q in qs])
    draws = draw_models(qs, trials=10, sigma=0.3, seed=5, biped=biped)  # sigma 0.3: non-PD draws are common
    assert sum(k for _, k, _ in draws) > 0  # some draws were rejected and redrawn ...
    for draw, k, low in draws:
        scale = draw.model().M_scale
        eig = np.linalg.eigvalsh(Ms * scale).min()
        assert eig > PD_FLOOR and eig == pytest.approx(low)  # ... and every accepted one is PD there
        assert draw.seed == trial_seed(5, draws.index((draw, k, low)), k)
    assert draws == draw_models(qs, trials=10, sigma=0.3, seed=5, biped=biped)


def test_run_uncertainty_is_seeded_and_reproducible():
    first = run_uncertainty(trials=2, sigma=0.1, seed=3, modes=["ideal"], duration=0.4, workers=1)["ideal"]
    again = run_uncertainty(trials=2, sigma=0.1, seed=3, modes=["ideal"], duration=0.4, workers=1)["ideal"]
    assert [t.draw for t in first.trials] == [t.draw for t in again.trials]
    for a, b in zip(first.trials, again.trials):
        np.testing.assert_array_equal(a.summary.qdot, b.summary.qdot)
        assert math.isfinite(a.summary.pd_min) and a.summary.pd_min > PD_FLOOR
    assert first.ideal_effective()  # the model error changes the ideal-side runs
    assert first.walked + first.stalled + first.falls == 2 and len(first.fall_times()) == first.falls
    assert first.nominal.t[-1] == pytest.approx(0.4)
    other = run_uncertainty(trials=2, sigma=0.1, seed=4, modes=["ideal"], duration=0.4, workers=1)["ideal"]
    assert [t.draw.seed for t in other.trials] != [t.draw.seed for t in first.trials]
    assert START_WINDOW > 0


def test_run_uncertainty_rejects_bad_arguments():
    with pytest.raises(ValueError, match="trials"):
        run_uncertainty(trials=0)
    with pytest.raises(ValueError, match="sigma"):
        run_uncertainty(trials=1, sigma=-0.1)


def _run(status: str, v: np.ndarray, t: np.ndarray):
    from walktune.batch.runner import RolloutSummary

    qdot = np.zeros((t.size, 9))
    qdot[:, 0] = v
    return RolloutSummary("x", status, "", float(t[-1]), {}, t=t, q=np.zeros((t.size, 9)), qdot=qdot)


def test_fig12_axis_shows_the_walking_runs_and_marks_the_falls(tmp_path):
    from PIL import Image

    from walktune.experiments.figures import speed_axis, uncertainty_figures
    from walktune.experiments.uncertainty import Trial, UncertaintyResult

    t = np.linspace(0.0, 10.0, 501)
    walking = [_run("walking", 0.8 + 0.1 * k * np.sin(3 * t) * (t > 1), t) for k in range(1, 4)]
    tf = t[t <= 3.5]
    falling = [_run("fell", np.where(tf < 2.5, 0.8, 0.8 - 5.3 * (tf - 2.5)), tf),   # tumbles to -4.5 m/s
               _run("fell", np.where(tf < 3.0, 0.8, 0.8 + 2.0 * (tf - 3.0)), tf)]   # pitches forward to 1.8
    trials = tuple(Trial(i, None, 0, math.nan, s) for i, s in enumerate(walking + falling))
    res = UncertaintyResult("joints", None, 0.1, 0, 10.0, walking[0], trials)
    lo, hi = speed_axis(res)
    v_walk = np.concatenate([s.qdot[:, 0] for s in walking])
    assert lo <= 0.0 and lo < v_walk.min() and hi > v_walk.max()
    assert lo > -0.5 and hi < 1.5     # not stretched by the falls (-4.5 and 1.8 m/s)
    (path,) = uncertainty_figures({"joints": res}, tmp_path)
    with Image.open(path) as im:
        assert im.format == "PNG"
        rgb = np.asarray(im.convert("RGB"), dtype=int)
    faint = 0.35 * np.array([31, 119, 180]) + 0.65 * 255             # the walking runs: tab:blue, alpha 0.35 on white
    blue = np.abs(rgb - faint).max(axis=2) < 25
    red = np.abs(rgb - [214, 39, 40]).max(axis=2) < 40
    rows = np.nonzero(blue.any(axis=1))[0]
    assert rows.size and rows.max() - rows.min() > 0.25 * rgb.shape[0]   # the walking band fills the axis
    assert red.sum() > 10                                            # the falls and their end marks
    # all runs fell, the nominal one too: nothing to fit the axis to
    fell = UncertaintyResult("joints", None, 0.1, 0, 10.0, falling[0],
                             tuple(Trial(i, None, 0, math.nan, s) for i, s in enumerate(falling)))
    assert speed_axis(fell) is None
    assert uncertainty_figures({"joints": fell}, tmp_path / "fell")[0].stat().st_size > 0


def test_the_command_exits_1_naming_a_run_that_raised(monkeypatch, capsys):
    """`walktune uncertainty` prints its counts, then one stderr line naming the first run that raised,
    and exits 1 (an error, never a fall), as `walktune robustness` does for an episode. run_uncertainty is
    replaced by a result with one raised run (the simulator would need a bug to raise)."""
    import walktune.experiments.uncertainty as U
    from walktune.batch.runner import RolloutSummary
    from walktune.cli import main
    from walktune.experiments.gaits import GAITS

    def summary(label, status):
        return RolloutSummary(label, status, "ValueError: boom" if status == "error" else "", 10.0, {})

    def fake_run(trials, sigma, seed, modes, spec, duration, **_):
        runs = tuple(U.Trial(i, ModelDraw(sigma, i), 0, 1.0, summary(f"run {i}", "error" if i == 1 else "walking"))
                     for i in range(trials))
        return {m: U.UncertaintyResult(m, GAITS["normal"], sigma, seed, duration, summary("nominal", "walking"), runs)
                for m in modes}

    monkeypatch.setattr(U, "run_uncertainty", fake_run)
    assert main(["uncertainty", "--trials", "3", "--actuation", "joints"]) == 1
    out, err = capsys.readouterr()
    assert "2 of 3 walked, 0 stalled, 0 fell" in out
    assert err == "walktune: error: 1 runs raised (errors, not counted as falls): run 1: ValueError: boom\n"
