"""numpy's least-squares solve without its wrapper's per-call overhead.

The impacts of eq. (5) with Coulomb friction (`walktune.contact.impact_friction`)
solve a few dozen small systems per impact; `numpy.linalg.lstsq`'s
argument checks, type promotion and error-state context cost more than
the LAPACK call itself (gelsd) on a 5 x 5 system. `lstsq_vector` calls
the same compiled routine numpy's own `lstsq` calls, so its solution is
the same numbers bit for bit (`tests/test_lstsq.py`), and falls back to
`numpy.linalg.lstsq` where that routine is not reachable or its result is
not finite (so a failure raises numpy's own `LinAlgError`, as before).
"""
from __future__ import annotations

import math

import numpy as np

try:  # numpy's compiled linear-algebra ufuncs (numpy >= 1.x keeps them there)
    from numpy.linalg import _umath_linalg as _U
    _GUFUNC = getattr(_U, "lstsq", None)
except ImportError:  # pragma: no cover - another numpy layout: the public function
    _GUFUNC = None

__all__ = ["lstsq_vector"]


def lstsq_vector(a: np.ndarray, b: np.ndarray, *, rcond: float) -> np.ndarray:
    """The minimum-norm least-squares solution x (n,) of a x = b: a (m, n)
    and b (m,) float arrays with m >= 1; rcond as `numpy.linalg.lstsq`'s
    (singular values below rcond times the largest count as zero). The
    same numbers as `numpy.linalg.lstsq(a, b, rcond=rcond)[0]`."""
    # (only finite input reaches the routine directly: gelsd was seen not to return on NaN input, and numpy's
    # public function raises its LinAlgError there; a private routine whose call changed falls back too. A
    # finite sum of the entries proves them all finite, for the cost of one reduction: an overflowing sum
    # of finite entries only sends the call to the fallback, numpy's own lstsq, with the same solution)
    if _GUFUNC is not None and a.dtype == _F8 and b.dtype == _F8 and a.ndim == 2 and b.ndim == 1:
        with np.errstate(all="ignore"):  # (the sums may overflow: silently, as the check needs)
            x = None
            if math.isfinite(_SUM(a, axis=None) + _SUM(b)):
                try:
                    x = _GUFUNC(a, b[:, None], rcond, signature="ddd->ddid")[0]
                except (TypeError, ValueError):
                    x = None
            if x is not None:
                sol: np.ndarray = x[:, 0].copy()
                if math.isfinite(_SUM(sol)):
                    return sol
    out: np.ndarray = np.linalg.lstsq(a, b, rcond=rcond)[0]
    return out


_F8 = np.dtype(np.float64)
_SUM = np.add.reduce
