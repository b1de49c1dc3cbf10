"""Shared helpers of the friction tests: eq. (7) with friction columns, checked against its own equations."""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from walktune.plant.friction import plant_flags


def kkt_case(seed):
    """A random eq. (7) system (M (9, 9) symmetric positive definite, hG (9,), A (10, 9), b (10,), Q (9,))."""
    rng = np.random.default_rng(seed)
    L = rng.normal(size=(9, 9))
    M = L @ L.T + 9 * np.eye(9)
    return M, rng.normal(size=9), rng.normal(size=(10, 9)), rng.normal(size=10), rng.normal(size=9)


def check_eq7_with_friction_columns(case, f, slip, mu, qdd, lam, dlam, lam_at: Callable[[np.ndarray], np.ndarray]):
    """Assert that (qdd, lam, dlam) of `case` (`kkt_case`'s M, hG, A, b, Q) in the mode of row flags f and
    slip signs slip (per foot) solve eq. (7) with friction columns: M qdd = Q - h - G + B^T lambda and
    C qdd = b on the held rows (B: a slipping point's normal row J_n - mu s J_t; the held rows those of
    `plant_flags`: without the slipping feet's no-slip rows), and dlam (d lambda / d Q) against a finite
    difference of lam_at(Q) (lambda is affine in Q). Returns the held rows' mask (the caller checks the
    released rows' multipliers: exactly 0, or within its tolerance)."""
    M, hG, A, b, Q = case
    fc = np.asarray(plant_flags(f, np.array(slip, float))).ravel()
    B = A.copy()
    for i in range(4):
        B[i] -= mu * slip[i // 2] * A[4 + i]
    held = fc == 1
    assert M @ qdd == pytest.approx(Q - hG + B[held].T @ lam[held], abs=1e-9)
    assert A[held] @ qdd == pytest.approx(b[held], abs=1e-9)
    dq = 1e-6 * np.eye(9)[3]
    lam2 = np.asarray(lam_at(Q + dq)).ravel()
    assert (lam2 - lam) / 1e-6 == pytest.approx(dlam[:, 3], abs=1e-6)
    return held
