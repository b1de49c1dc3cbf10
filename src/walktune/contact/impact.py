"""Plastic impacts by Gauss's principle, eq. (5)."""
from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING, Literal, overload

import numpy as np
from numpy.typing import ArrayLike

from walktune.contact.constraints import active_rows, parse_active
from walktune.contact.lstsq import lstsq_vector

if TYPE_CHECKING:
    from walktune.model.biped import Biped


@overload
def impact(biped: Biped, q: ArrayLike, qdot_minus: ArrayLike, active: Iterable[str], slope: float = ...,
           locked: Iterable[str] = ..., return_impulse: Literal[False] = ..., *,
           model: tuple[np.ndarray, np.ndarray] | None = ..., bilateral: Iterable[str] = ...) -> np.ndarray: ...
@overload
def impact(biped: Biped, q: ArrayLike, qdot_minus: ArrayLike, active: Iterable[str], slope: float = ...,
           locked: Iterable[str] = ..., *, return_impulse: Literal[True],
           model: tuple[np.ndarray, np.ndarray] | None = ...,
           bilateral: Iterable[str] = ...) -> tuple[np.ndarray, np.ndarray]: ...
@overload
def impact(biped: Biped, q: ArrayLike, qdot_minus: ArrayLike, active: Iterable[str], slope: float = ...,
           locked: Iterable[str] = ..., return_impulse: bool = ..., *,
           model: tuple[np.ndarray, np.ndarray] | None = ...,
           bilateral: Iterable[str] = ...) -> np.ndarray | tuple[np.ndarray, np.ndarray]: ...


def impact(biped: Biped, q: ArrayLike, qdot_minus: ArrayLike, active: Iterable[str], slope: float = 0.0,
           locked: Iterable[str] = (), return_impulse: bool = False, *,
           model: tuple[np.ndarray, np.ndarray] | None = None,
           bilateral: Iterable[str] = ()) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Eq. (5): qdot+ = argmin (v - v-)^T M (v - v-) s.t. A_h v >= 0, A_n v = 0.

    q, qdot_minus: (9,). active: names among toe_r, heel_r, toe_l, heel_l
    (their normal rows >= 0: a point may leave the ground; their no-slip rows
    = 0) and knee_r, knee_l (stop rows >= 0: a knee may flex). locked: knees
    whose stop row is held as an equality (the locking knee). Returns qdot+
    (9,), and with return_impulse also the impulses (k,) of the rows
    (unilateral rows first, then no-slip rows, in ROWS order; N s, N m s).
    model: (M (9, 9), A (10, 9)) at q if the caller has them (the
    simulator's compiled kernels), else computed from `biped`. bilateral:
    names among `active` (not locked) whose unilateral row (a point's
    normal row, a knee's stop row) is held as an equality, A_i v+ = 0 with
    an impulse of either sign (`walktune.sim.rebound`: a rebound below the
    event location's resolution); their impulses follow the locked knees'.

    Solved through its dual, a bounded least-squares problem (an active-set
    guess checked against the KKT conditions, else scipy's BVLS):
    with M = R^T R and C = A R^-1, Lambda = argmin |C^T Lambda + R v-|^2 with
    Lambda >= 0 on the unilateral rows, and v+ = R^-1 (R v- + C^T Lambda)
    (Moreau's decomposition: R v+ is the projection of R v- on the
    admissible cone). Exact for redundant or rank-deficient rows.
    """
    names = parse_active(active)
    locked = parse_active(locked)
    hold = parse_active(bilateral)
    if model is None:
        M = biped.mass_matrix(q)
        A_all, _ = biped.constraint_rows(q, qdot_minus, slope)
    else:
        M, A_all = model
    R = np.linalg.cholesky(M).T  # M = R^T R, R upper triangular
    Rinv = np.linalg.inv(R)
    uni, slip = active_rows([a for a in names if a not in locked])
    eq_knees = [8 + ("knee_r", "knee_l").index(k) for k in locked]
    if hold:  # (their unilateral rows moved to the equalities, after the locked knees)
        eq_rows, _ = active_rows(hold)
        uni = [r for r in uni if r not in eq_rows]
        eq_knees = eq_knees + eq_rows
    rows = uni + slip + eq_knees
    v = np.asarray(qdot_minus, float)
    if not rows:
        return (v.copy(), np.zeros(0)) if return_impulse else v.copy()
    A = A_all[rows]
    C = A @ Rinv
    w = R @ v
    lam = _active_set(C, w, len(uni))
    if lam is None:
        # scipy.optimize is imported here, for this rare fallback only: importing it
        # costs about 0.2 s, a third of a whole `walktune simulate`'s start-up
        from scipy.optimize import lsq_linear

        lb = np.concatenate((np.zeros(len(uni)), np.full(len(slip) + len(eq_knees), -np.inf)))
        ub = np.inf * np.ones(len(rows))
        sol = lsq_linear(C.T, -w, bounds=(lb, ub), method="bvls", tol=1e-14, lsmr_tol=None)
        lam = sol.x
    v_plus = Rinv @ (w + C.T @ lam)
    return (v_plus, lam) if return_impulse else v_plus


#: m/s (rad/s): a released unilateral row may approach its surface this fast
#: after the impact and still count as satisfying the KKT conditions
_KKT_TOL = 1e-10


def _active_set(C: np.ndarray, w: np.ndarray, n_uni: int, max_iter: int = 12) -> np.ndarray | None:
    """Fast path of eq. (5)'s dual: impulses Lambda (k,) or None.

    An active-set guess of which unilateral rows carry an impulse (all at
    first), solved as an equality problem (minimum-norm least squares) and
    corrected one row at a time: the most pulling kept row is released, or
    else the released row that would move into its surface fastest is kept
    again. A guess is accepted only where it meets the KKT conditions of the
    bounded problem: Lambda >= 0 on the kept unilateral rows and A_i v+ >= 0
    on the released ones (the dual's gradient is A v+ = C (w + C^T Lambda)).
    The problem is convex, so a KKT point is its solution; when no guess
    passes within max_iter, None (the caller runs BVLS).
    """
    k = C.shape[0]
    keep = np.ones(k, dtype=bool)
    # (the ufuncs' and methods' own calls: what np.flatnonzero, ndarray.min and np.argmin call, without their
    # Python wrappers; the same results)
    least = np.minimum.reduce
    for _ in range(max_iter):
        lam = np.zeros(k)
        idx = keep.nonzero()[0]
        if idx.size:
            lam[idx] = lstsq_vector(C[idx].T, -w, rcond=1e-10)  # (np.linalg.lstsq's numbers)
        pull = np.where(keep[:n_uni], lam[:n_uni], 0.0)
        if least(pull, initial=0.0) < 0:
            keep[int(pull.argmin())] = False
            continue
        rate = np.where(keep[:n_uni], 0.0, C[:n_uni] @ (w + C.T @ lam))
        if least(rate, initial=0.0) < -_KKT_TOL:
            keep[int(rate.argmin())] = True
            continue
        return lam
    return None
