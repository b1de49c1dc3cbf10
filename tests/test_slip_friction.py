"""The friction work and slip distance of `walktune.sim.metrics.slip_friction` against hand-integrated cases,
and the recorded sample at a slip event located where the old mode's forces are not defined."""
from __future__ import annotations

import math

import numpy as np
import pytest

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.plant.layout import AUX
from walktune.sim.metrics import slip_friction
from walktune.sim.rollout import Rollout


def _aux(slip, f_t, v_t):
    aux = np.zeros((len(f_t), AUX.size))
    for i in range(len(f_t)):
        AUX.put(aux[i], "slip", slip[i])
        AUX.put(aux[i], "f_t", f_t[i])
        AUX.put(aux[i], "v_t", v_t[i])
    return aux


def test_the_trapezoid_of_the_friction_power_over_intervals_slipping_the_same_way():
    """Right foot slips forward over [0, 2] s with F_t = -10 N, v_t = 0.1 + 0.1 t: work -10 * (0.2 + 0.2) =
    -4 J by the trapezoid (exact for a linear power), distance 0.4 m; the left foot sticks (nothing)."""
    t = np.array([0.0, 1.0, 2.0])
    aux = _aux([(1, 0)] * 3, [(-10.0, 5.0)] * 3, [(0.1, 0.0), (0.2, 0.0), (0.3, 0.0)])
    got = slip_friction(t, aux)
    assert np.isclose(got["friction_work"], -4.0, rtol=1e-14) and np.isclose(got["slip_distance"][0], 0.4)
    assert got["slip_distance"][1] == 0.0


def test_a_sample_whose_friction_force_is_not_finite_counts_with_its_intervals_other_end():
    """A NaN force at the middle sample (an event where the contact problem has no solution): each of its
    two intervals is a rectangle of its finite end (-1 and -3 J: -4 J in all), never NaN; an interval
    with neither end finite is left out."""
    t = np.array([0.0, 1.0, 2.0])
    aux = _aux([(1, 0)] * 3, [(-10.0, 0.0), (np.nan, 0.0), (-10.0, 0.0)], [(0.1, 0.0), (0.2, 0.0), (0.3, 0.0)])
    assert np.isclose(slip_friction(t, aux)["friction_work"], -1.0 - 3.0, rtol=1e-14)
    aux = _aux([(1, 0)] * 3, [(np.nan, 0.0), (np.nan, 0.0), (-10.0, 0.0)], [(0.1, 0.0), (0.2, 0.0), (0.3, 0.0)])
    assert np.isclose(slip_friction(t, aux)["friction_work"], -3.0, rtol=1e-14)


def _v081_at_mu_08(biped):
    gains = wt.Gains.from_yaml(resolve_gains_path("v0.81"))
    return wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=2.7, friction=0.8)


def test_v081_at_mu_08_records_finite_forces_a_slip_event_from_its_new_modes_side(monkeypatch):
    """v0.81 at mu 0.8 (tests/test_friction_painleve.py's rollout): a slip event is located where the old mode's
    KKT matrix is singular, so the driver's sample there (the old mode) has no finite forces. Recorded from the
    new mode's side, every sample's forces are finite; that sample's are the new mode's first sample's (which the
    driver records at the same t) to 1e-9 relative, with its slip signs and held set; every other sample is the
    driver's record bit for bit (against the record without the new side: the method switched off); the friction
    work is the plain trapezoid of F_t v_t over the record (no guard needed), and the old record's value (its
    guard's rectangle) to 1e-9 relative."""
    biped = wt.Biped.default()
    new = _v081_at_mu_08(biped)
    with monkeypatch.context() as mp:
        mp.setattr(Rollout, "_defined_event_sample", lambda self, x: None)
        old = _v081_at_mu_08(biped)
    bad = np.flatnonzero(~np.isfinite(old.friction_force).all(axis=1) | ~np.isfinite(old.forces).all(axis=1))
    assert len(bad) >= 1
    assert np.isfinite(new.friction_force).all() and np.isfinite(new.forces).all()
    assert np.array_equal(new.t, old.t) and np.array_equal(new.q, old.q) and np.array_equal(new.qdot, old.qdot)
    kinds = {e.t: e.kind for e in new.events}
    for i in bad:
        assert kinds[new.t[i]] == "slip" and new.t[i + 1] == new.t[i]
        for a in (new.friction_force, new.forces):
            assert a[i] == pytest.approx(a[i + 1], rel=1e-9, abs=1e-9 * np.abs(a[i + 1]).max())
        assert np.array_equal(new.slip[i], new.slip[i + 1]) and new.active[i] == new.active[i + 1]
    keep = np.setdiff1d(np.arange(len(new.t)), bad)
    for name in ("friction_force", "forces", "slip", "slip_velocity", "u", "active"):
        assert np.array_equal(getattr(new, name)[keep], getattr(old, name)[keep]), name
    work = 0.0
    for foot in (0, 1):
        sl, p = new.slip[:, foot], new.friction_force[:, foot] * new.slip_velocity[:, foot]
        same = (sl[1:] != 0) & (sl[1:] == sl[:-1])
        work += float(np.sum(same * np.diff(new.t) * 0.5 * (p[1:] + p[:-1])))
    assert new.metrics.friction_work == pytest.approx(work, rel=1e-12)
    assert math.isfinite(old.metrics.friction_work)
    assert new.metrics.friction_work == pytest.approx(old.metrics.friction_work, rel=1e-9)
