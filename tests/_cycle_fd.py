"""The cycle form's tests' check of a problem's exact rows against central differences of its own values
(`check_columns`: tests/test_optimize_cycle.py's one node, tests/test_optimize_cycle_steps.py's two)."""
from __future__ import annotations

import numpy as np
import pytest

__all__ = ["check_columns", "values"]


def values(pt) -> np.ndarray:
    """A `CyclePoint`'s values in the rows' order: cot, closure, speed, rho."""
    return np.r_[pt.cot, pt.closure, pt.speed, pt.rho]


def check_columns(prob, x, exact, columns, *, h: float = 1e-5) -> None:
    """Each of `columns` of exact (the rows d (cot, closure, speed, rho) / dx at x) against the central difference
    of prob's values at x +- h along that variable: O(h^2) truncation and ~1e-11 / h event-location noise, within
    2e-5 of the largest entry (at least 1); rho's within 1e-3 relative (1e-6 absolute)."""
    for k in columns:
        xp, xm = x.copy(), x.copy()
        xp[k] += h
        xm[k] -= h
        a, b = prob.evaluate(xp), prob.evaluate(xm)
        assert a.ok and b.ok, k
        fd = (values(a) - values(b)) / (2 * h)
        assert np.abs(exact[:, k] - fd).max() <= 2e-5 * max(1.0, np.abs(fd).max()), (k, exact[:, k], fd)
        assert exact[-1, k] == pytest.approx(fd[-1], rel=1e-3, abs=1e-6), k
