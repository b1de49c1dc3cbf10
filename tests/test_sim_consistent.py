"""The mode selection's early consistency test (walktune.sim.consistent) against the violation it stands for.

`consistent` must say True exactly where `walktune.sim.reset._violation` (the selection's violation:
`walktune.sim.modes.violation` plus `walktune.sim.friction.friction_violation`) is 0: checked by brute force
over every trial mode and slip option of synthetic worlds of evaluations (walktune.testing.trial_world:
entries around the selection's bounds, feet at rest, moving and at the slip threshold), both resolutions,
with and without friction; and at the edges of the sum: a term that rounds to 0 once weighed (a subnormal
pull), a term on its bound, the smallest positive term. The selection's own use is checked in
tests/test_select_screen.py (the screened selection, which returns at `consistent`, against the unscreened
one, which sums the violations, at every event of recorded rollouts).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from walktune.plant.layout import AUX, FORCE_ROWS
from walktune.plant.mode import Mode
from walktune.plant.variant import Sliding
from walktune.sim import reset
from walktune.sim.consistent import consistent
from walktune.sim.friction import SLIP_VEL_TOL, slip_options
from walktune.sim.modes import ACC_TOL, Preference, candidate_modes
from walktune.testing.trial_world import TrialWorld

_FORCE_IDX = np.arange(AUX.slice("lam").start, AUX.slice("lam").stop)[list(FORCE_ROWS)]


def _agree(mode, cand, aux, stuck, resolution, friction):
    want = reset._violation(mode, cand, aux, stuck, resolution=resolution, friction=friction) == 0.0
    assert consistent(mode, cand, aux, stuck, resolution=resolution, friction=friction) == want, (mode, cand)
    return want


@pytest.mark.parametrize("friction", [0.8, 0.3, math.inf])
def test_consistent_is_a_zero_violation_over_synthetic_worlds(friction):
    rng = np.random.default_rng(3)
    seen = {True: 0, False: 0}
    for seed in range(40):
        world = TrialWorld(seed, nonfinite=0.0)
        cand, fwd = int(rng.integers(1, 64)), int(rng.integers(0, 4))
        for base in candidate_modes(cand, sliding=True, max_sliding=3, prefer=Preference.CONTACTS, fwd=fwd):
            _, stuck = world.evaluate(np.zeros(18), base)
            for mode in slip_options(base, stuck) if math.isfinite(friction) else [base]:
                _, aux = world.evaluate(np.zeros(18), mode)
                for resolution in (Sliding.QP, Sliding.BLEND):
                    seen[_agree(mode, cand, aux, stuck, resolution, friction)] += 1
    assert seen[True] > 50 and seen[False] > 1000  # both answers were exercised


def test_consistent_counts_the_terms_as_the_sum_does_at_its_edges():
    """A held foot point's pull of a subnormal force weighs (x 1e-3) to 0 in the sum: consistent; the
    smallest pull that survives the weight, and a free candidate's gap acceleration just past its tolerance,
    are not; a foot exactly at the slip threshold sticks; one just past it does not."""
    mode, cand = Mode(0b0001, 0, 0b11), 0b0011  # toe_r held, heel_r a free candidate
    base = np.zeros(AUX.size)
    for force, gdd, vt, want in [(-1e-322, 0.0, 0.0, True), (-1e-318, 0.0, 0.0, False), (5.0, -ACC_TOL, 0.0, True),
                                 (5.0, -ACC_TOL * (1 + 1e-9), 0.0, False), (5.0, 0.0, SLIP_VEL_TOL, True),
                                 (5.0, 0.0, SLIP_VEL_TOL * (1 + 1e-9), False)]:
        aux = base.copy()
        aux[_FORCE_IDX[0]] = force
        aux[AUX.slice("gdd").start + 1] = gdd
        aux[AUX.slice("v_t").start] = vt
        for friction in (0.8, math.inf):
            if friction == math.inf and vt:
                continue  # (the foot's velocity is a friction term only)
            assert _agree(mode, cand, aux, aux, Sliding.QP, friction) == want, (force, gdd, vt, friction)
