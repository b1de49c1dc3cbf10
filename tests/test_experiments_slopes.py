"""Experiment 5 (slopes): the gains, and an initial state that lies on the slope's ground line."""
from __future__ import annotations

import math

import numpy as np
import pytest

import walktune as wt
from walktune.config import repo_configs_dir
from walktune.experiments.slopes import (
    SLOPE_CASES,
    VARIANT_CASES,
    SlopeCase,
    run_slopes,
    slope_gains,
    slope_initial_state,
)

FEET = ("toe_r", "heel_r", "toe_l", "heel_l")


def height_above_line(point: np.ndarray, slope: float) -> float:
    """Signed distance of a point above the line through the origin at angle `slope`."""
    return float(-math.sin(slope) * point[0] + math.cos(slope) * point[1])


@pytest.mark.parametrize("deg", [5.0, -5.0, 0.0])
def test_initial_state_has_both_feet_flat_on_the_slope_line(biped, deg):
    slope = math.radians(deg)
    q = slope_initial_state(slope, biped)
    P = biped.points(q)
    for name in FEET:  # every foot point on the ground line (computed here, not by the model's gaps)
        assert abs(height_above_line(P[name], slope)) < 1e-9, name
    assert q[5] == pytest.approx(slope, abs=1e-9) and q[8] == pytest.approx(slope, abs=1e-9)  # soles along it
    assert q[4] - q[3] == pytest.approx(0.0, abs=1e-9) and q[7] - q[6] == pytest.approx(0.0, abs=1e-9)  # straight knees
    for side in ("r", "l"):  # the rest of the biped above the ground
        for name in (f"knee_{side}", f"ankle_{side}", "hip", "com", "torso_top"):
            assert height_above_line(P[name], slope) > 0.05, name
    # close to fig5: the projection moves it by less than 0.2 rad / 2 cm
    fig5 = np.array([0, 1.24, 1.5, 1.86, 1.86, 0, 1.23, 1.23, 0])
    assert np.abs(q[:2] - fig5[:2]).max() < 0.02
    assert np.abs(q[2:] - fig5[2:]).max() < 0.2
    assert q[2] == pytest.approx(1.5, abs=0.01)  # the torso keeps its angle


def test_simulator_keeps_the_slope_start_on_the_ground(biped):
    """simulate(slope=...) starts from exactly that state: settling it is a no-op."""
    slope = math.radians(5.0)
    q = slope_initial_state(slope, biped)
    res = wt.simulate(biped, slope_gains(SLOPE_CASES[0]), q, duration=0.05, slope=slope, actuation="ideal",
                      touching=FEET)
    np.testing.assert_allclose(res.q[0], q, atol=1e-12)
    gaps = np.array([biped.gaps(q, slope)[:4] for q in res.q])
    assert gaps.min() > -1e-5  # no foot point sinks into the slope


def test_slope_gains_change_only_the_four_parameters():
    table3 = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table3.yaml")
    up, down = SLOPE_CASES[0], SLOPE_CASES[1]
    g_up, g_down = slope_gains(up), slope_gains(down)
    assert g_up.get("th_b") == pytest.approx(80.0) and g_down.get("th_b") == pytest.approx(90.0)
    changed = {"th_b", "k_d3@1", "k_d3@2", "th_l@2", "th_l@3", "th_a@3"}
    for name in table3.names():
        if name not in changed:
            assert g_up.get(name) == table3.get(name), name
    for g in (g_up, g_down):
        assert g.get("th_a@3") == pytest.approx(15.0) and g.get("th_a@4") == table3.get("th_a@4") == 0
        assert g.get("th_l@2") == g.get("th_l@3") == pytest.approx(128.0)
        assert g.get("th_l@1") == table3.get("th_l@1") == 67
        assert g.get("k_d3@1") == g.get("k_d3@2") == 50.0 and g.get("k_d3@4") == table3.get("k_d3@4")
    variants = {c.key: slope_gains(c) for c in VARIANT_CASES}
    assert variants["uphill_thl1"].get("th_l@1") == pytest.approx(128.0)
    assert variants["uphill_thl1"].get("th_l@2") == table3.get("th_l@2") == 125
    assert variants["downhill_tha34"].get("th_a@4") == pytest.approx(15.0)


def test_run_slopes_short(biped):
    cases = (SlopeCase("uphill", 5.0, 80.0), SlopeCase("downhill", -5.0, 90.0))
    res = run_slopes(["ideal"], duration=0.3, workers=1, cases=cases)
    assert len(res.runs) == 2
    for run in res.runs:
        assert np.abs(run.gaps0).max() < 1e-9
        assert run.summary.t[0] == 0.0 and run.summary.t[-1] == pytest.approx(0.3)
        np.testing.assert_allclose(run.summary.q[0], run.q0, atol=1e-12)
    up, down = res.get("uphill", "ideal"), res.get("downhill", "ideal")
    assert up.q0[5] > 0 > down.q0[5]
