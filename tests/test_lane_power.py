"""The positive joint power in a contact mode's lane library (`compiled.LaneKernels.powers`, the power's
outputs of `point.point_function`) against CasADi's evaluation of the generic power function
(`point.power_function`, the flags in p) at the states of a traced `joints` stride, with random tangents:
the mode's specialization (its flags as constants) and the lane C change nothing but round-off."""
from __future__ import annotations

import numpy as np
import pytest

from walktune.plant.mode import FLAGS
from walktune.stability.sensitivity import plant
from walktune.stability.sensitivity.compiled import ensure, mode_key
from walktune.stability.sensitivity.point import power_function

from _lane_c import joints_phases


@pytest.fixture(scope="module")
def phase():
    """(variant, p, sample states (n, 18)) of the first located phase of tuned_efficient's `joints` stride."""
    biped, phases = joints_phases()
    ev = next(e for e in phases if e["located"] is not None and len(e["steps"][1]) > 4)
    Xs, _ = ev["steps"]
    return biped, ev["variant_old"], np.asarray(ev["p_old"], float), np.vstack([Xs, ev["x_in"]])


def test_mode_library_power_matches_the_generic_power(phase):
    biped, variant, p, X = phase
    pf = plant.functions_for(biped, variant)
    ensure([pf.lane_library(p)])  # the compiler of `ensure` (one library here)
    kern = pf.kernels("lanes", p)
    assert mode_key(p[FLAGS]) in kern.so.name
    rng = np.random.default_rng(7)
    n, ncol = X.shape[0], 6  # two lane groups, the second one half full
    Vs = rng.normal(size=(18, ncol, n))
    W = rng.normal(size=(plant.NP, ncol))
    W[FLAGS] = 0.0  # the flags are constants of the mode (the generic function's flag tangents do not apply)
    pw, dpw = pf.power_kernels("lanes").powers(p, X, Vs, W)
    ref = power_function(biped, pf.variant)
    assert np.all(np.isfinite(pw)) and pw.max() > 0
    for i in range(n):
        for c in range(ncol):
            r_pw, r_d = (float(o) for o in ref(X[i], p, Vs[:, c, i], W[:, c]))
            assert pw[i] == pytest.approx(r_pw, rel=1e-12, abs=1e-12), i
            assert dpw[i, c] == pytest.approx(r_d, rel=1e-9, abs=1e-9 * max(1.0, abs(r_d))), (i, c)
    # the flow of the same library's function at a sample against CasADi's SX evaluation of the mode's point
    # function (the outputs beside the power's)
    fn = pf.lane_library(p)[1]()
    f_ref = np.array(fn(X[0], p, Vs[:, 0, 0], W[:, 0])[0]).ravel()
    f_lib, _, _, _ = kern.event_tangent(X[0], p, Vs[:, :1, 0], W[:, :1])
    assert np.allclose(f_lib, f_ref, rtol=1e-12, atol=1e-12)
