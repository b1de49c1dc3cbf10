"""The recorded trajectory of a rollout: its sample buffers.

A sample is the time t (s), the integrated vector z (`walktune.sim.adaptive.NZ`:
the state x (18,) and the work integrals), the aux outputs there
(`walktune.plant.layout.AUX`) and the mode's two words (held set, forward
flags). The compiled driver writes the rows between events; the buffers
start at `n_max` rows and double on demand up to `n_cap` (then the step
budget is exhausted: `Ended`).
"""
from __future__ import annotations

import numpy as np

from walktune.plant.layout import AUX, NX
from walktune.plant.mode import Mode
from walktune.sim.adaptive import NZ
from walktune.sim.status import Ended, Status

__all__ = ["Samples"]


class Samples:
    """Sample buffers of `n_max` rows, growing up to `n_cap`: T (N,), Z (N, NZ)
    and its view X (N, 18), AUXS (N, NAUX), ACT and FWD (N,); n rows used."""

    def __init__(self, n_max: int, n_cap: int):
        self.n_max, self.n_cap = n_max, n_cap
        self.T = np.empty(n_max)
        self.Z = np.zeros((n_max, NZ))
        self.X = self.Z[:, :NX]
        self.AUXS = np.empty((n_max, AUX.size))
        self.ACT = np.empty(n_max, dtype=np.int64)
        self.FWD = np.empty(n_max, dtype=np.int64)
        self.n = 0

    @property
    def room(self) -> int:
        return self.n_max - self.n

    def grow(self) -> None:
        """Double the buffers, or end at the step budget."""
        if self.n_max >= self.n_cap:
            raise Ended(Status.BUDGET, f"step budget ({self.n_cap} steps) exhausted at t = {self.T[self.n - 1]:.3f} s")
        n_max = min(2 * self.n_max, self.n_cap)
        for name in ("T", "Z", "AUXS", "ACT", "FWD"):
            old = getattr(self, name)
            new = np.zeros((n_max,) + old.shape[1:], dtype=old.dtype)
            new[:self.n] = old[:self.n]
            setattr(self, name, new)
        self.X = self.Z[:, :NX]
        self.n_max = n_max

    def record(self, t: float, x: np.ndarray, aux: np.ndarray, mode: Mode) -> None:
        """A sample: t, x (18,) or z (NZ,: with the work integrals), aux, in `mode`."""
        n = self.n
        if n >= self.n_max:
            self.grow()
        self.T[n], self.AUXS[n], self.ACT[n], self.FWD[n] = t, aux, mode.act, mode.fwd
        self.Z[n, :len(x)] = x
        self.n = n + 1

    def written(self, k: int, mode: Mode) -> None:
        """The driver wrote k rows from row n, in `mode`."""
        self.ACT[self.n:self.n + k] = mode.act
        self.FWD[self.n:self.n + k] = mode.fwd
        self.n += k
