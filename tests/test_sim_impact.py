"""The active-set fast path of eq. (5) gives BVLS's answer (brute force over random impacts)."""
import importlib

import numpy as np

import walktune as wt

impact_module = importlib.import_module("walktune.contact.impact")
NAMES = ("toe_r", "heel_r", "toe_l", "heel_l", "knee_r", "knee_l")


def test_fast_path_equals_bvls(biped, monkeypatch):
    rng = np.random.default_rng(0)
    q0 = wt.initial_state("fig4", biped)
    for _ in range(150):
        q = q0 + rng.normal(size=9) * 0.05
        qd = rng.normal(size=9)
        names = [c for c in NAMES if rng.random() < 0.5] or ["heel_r"]
        fast = impact_module.impact(biped, q, qd, names)
        with monkeypatch.context() as m:
            m.setattr(impact_module, "_active_set", lambda *a, **k: None)  # BVLS only
            ref = impact_module.impact(biped, q, qd, names)
        assert np.allclose(fast, ref, atol=1e-8, rtol=1e-8), names
    # the fast path is exercised: count the cases it accepts
    accepted = 0
    for _ in range(50):
        q = q0 + rng.normal(size=9) * 0.05
        qd = rng.normal(size=9)
        M = biped.mass_matrix(q)
        R = np.linalg.cholesky(M).T
        A, _ = biped.constraint_rows(q, qd)
        C = np.linalg.solve(R.T, A[[0, 1, 4, 5]].T).T
        accepted += impact_module._active_set(C, R @ qd, 2) is not None
    assert accepted > 25
