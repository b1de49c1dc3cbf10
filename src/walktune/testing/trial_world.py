"""A test-only world of trial-mode evaluations for the mode selection (`walktune.sim.reset.select_mode`).

`TrialWorld.evaluate(x, mode)` returns (guards, aux) drawn from a seeded
generator keyed by what each entry depends on in the plant, and no more:
the release force of a sliding constraint (aux "alpha") by the held set,
the feet's slip signs and the constraint (`walktune.sim.screen`'s premise),
a foot's velocity along the ground ("v_t") by the held set and the foot,
everything else (forces, gap accelerations, KKT multipliers "nu", the
tangential forces and accelerations, the guards) by the whole mode; now and
then an aux is not finite. The entries sit around the selection's bounds,
so some modes are consistent and many are not, and some feet move at
about the slip threshold: enough cases to compare the screened selection
with the unscreened one by brute force over many worlds.
"""
from __future__ import annotations

import numpy as np

from walktune.plant.layout import AUX, FORCE_ROWS, GUARDS
from walktune.plant.mode import Mode
from walktune.sim.friction import SLIP_VEL_TOL

__all__ = ["TrialWorld"]

_FORCE_IDX = np.arange(AUX.slice("lam").start, AUX.slice("lam").stop)[list(FORCE_ROWS)]
_GDD, _ALPHA, _NU = AUX.slice("gdd"), AUX.slice("alpha"), AUX.slice("nu")
_FT, _VT, _AT = AUX.slice("f_t"), AUX.slice("v_t"), AUX.slice("a_t")


class TrialWorld:
    """seed: the world's numbers; nonfinite: the chance (0-1) that a mode's aux has a NaN. Counts its
    evaluations (`calls`)."""

    def __init__(self, seed: int, *, nonfinite: float = 0.03):
        self.seed = int(seed)
        self.nonfinite = float(nonfinite)
        self.calls = 0
        # how hard the world's modes are to make consistent: the means of its forces (N) and gap
        # accelerations (m/s^2), from mostly consistent to mostly not
        harsh = self._rng(0).random()
        self._force_mean = 80.0 - 250.0 * harsh
        self._gdd_mean = 1.0 - 3.0 * harsh

    def _rng(self, *key: int) -> np.random.Generator:
        return np.random.default_rng([self.seed, *key])

    def _vt(self, act: int, foot: int) -> float:
        """m/s: the foot at rest, moving, or at about the slip threshold (by the held set alone)."""
        rng = self._rng(1, act, foot)
        kind = rng.integers(0, 4)
        sign = 1.0 if rng.random() < 0.5 else -1.0
        if kind == 0:
            return sign * 0.03
        if kind == 1:
            return sign * SLIP_VEL_TOL * (1.0 + rng.normal(0.0, 1e-4))
        return sign * abs(rng.normal(0.0, 1e-8))

    def _release(self, act: int, slip: tuple[int, int], j: int) -> float:
        """N: the release force of constraint j (by the held set, the slip signs and j alone)."""
        return float(self._rng(2, act, slip[0] + 1, slip[1] + 1, j).normal(20.0, 40.0))

    def evaluate(self, x: np.ndarray, mode: Mode) -> tuple[np.ndarray, np.ndarray]:
        """(guards (NG,), aux (NAUX,)) of `mode` in this world (x is not read: one state per world)."""
        self.calls += 1
        rng = self._rng(3, mode.act, mode.slide, mode.fwd, mode.slip[0] + 1, mode.slip[1] + 1)
        aux = rng.normal(0.0, 1.0, AUX.size)
        aux[_FORCE_IDX] = rng.normal(self._force_mean, 100.0, len(_FORCE_IDX))
        aux[_GDD] = rng.normal(self._gdd_mean, 1.0, 6)
        aux[_NU] = rng.normal(3.0, 4.0, 6)
        aux[_ALPHA] = [self._release(mode.act, mode.slip, j) for j in range(6)]
        aux[_FT] = rng.normal(0.0, 60.0, 2)
        aux[_AT] = rng.normal(0.0, 1.0, 2)
        aux[_VT] = [self._vt(mode.act, foot) for foot in (0, 1)]
        if rng.random() < self.nonfinite:
            aux[rng.integers(0, AUX.size)] = np.nan
        return rng.normal(0.0, 1.0, GUARDS.size), aux
