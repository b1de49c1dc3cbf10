"""Experiment 4 (model uncertainty): seeded, reproducible, symmetric, positive-definite draws."""
from __future__ import annotations

import math

import numpy as np
import pytest

from walktune.experiments.gaits import initial_q
from walktune.experiments.runner import ModelDraw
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
