"""Plastic impacts with Coulomb friction: eq. (5) with the friction cone (sliding impacts).

Eq. (5) holds every arriving and held point's no-slip row at zero, whatever
the tangential impulse. With a finite Coulomb coefficient mu the impulse
must lie in the cone instead: the impulse form of a plastic impact with
Coulomb friction (Glocker & Pfeiffer's impulse LCP; Stewart & Trinkle
1996; Brogliato, Nonsmooth Mechanics, ch. 4), with each foot in the impact
(its toe and heel slide as one, as in the flow: `walktune.plant.friction`)

- STICKING: its no-slip rows held (post-impact tangential velocity zero),
  its tangential impulse P_t (the sum of its no-slip rows' impulses) in the
  cone |P_t| <= mu P_n, P_n the sum of its points' normal impulses; or
- SLIDING with sign s = +1 / -1: its no-slip rows released, each of its
  points i pushed along its own tangent row by the impulse -mu s P_n,i (so
  |P_t| = mu P_n: on the cone's boundary), and the foot's post-impact slip
  velocity v_t (its toe's tangent row if the toe takes a normal impulse,
  else its heel's, as the flow's `friction_terms`) has the sign s, or is
  zero;

the normal rows still plastic (P_n,i >= 0, A_n,i v+ >= 0, one of them zero)
and the knee rows as in eq. (5). For a combination of foot states the
post-impact velocity is eq. (5)'s Gauss least-constraint problem with the
sliding points' columns J_n,i - mu s J_t,i (as eq. (7)'s friction columns):

    M (v+ - v-) = B_S^T P_S,   A_S v+ = 0 on the rows S holding an impulse,

solved for the unilateral rows' active set like eq. (5) (all held first,
then the most pulling row released or the most penetrating one held again;
every subset when that does not settle). The combinations are tried in this
order, the first consistent one taken:

1. every foot sticking: exactly `walktune.contact.impact.impact` (eq. (5)),
   so a large mu gives today's impact bit for bit whenever its impulses lie
   in the cone;
2. one foot sliding (each foot in turn, right first), its sign first
   s = -sign(P_t) of the sticking impact (the friction impulse continues
   the no-slip impulse), then -s;
3. both feet sliding, in the same sign order.

When none is consistent (a Painleve-like impact: the non-symmetric
impulse LCP has no solution among them), the least-violating one is taken
and reported (`FrictionImpact.consistent` False; the simulator counts it
with the inconsistent modes). Where several are consistent (the LCP's
solution need not be unique), the first in that order: sticking before
sliding, as the flow's mode selection prefers (`walktune.sim.friction`).
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from itertools import product
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from walktune.contact.constraints import active_rows, parse_active
from walktune.contact.impact import impact
from walktune.contact.lstsq import lstsq_vector

if TYPE_CHECKING:
    from walktune.model.biped import Biped

__all__ = ["IMPULSE_TOL", "VELOCITY_TOL", "FrictionImpact", "friction_impact"]

#: N s: how far an impulse may leave its bound (a normal impulse below 0, a
#: sticking foot's tangential impulse beyond the cone) and still count as consistent
IMPULSE_TOL = 1e-9
#: m/s: how fast a released row may approach its surface, or a sliding foot
#: move against its sign, and still count as consistent
VELOCITY_TOL = 1e-10


@dataclass(frozen=True)
class FrictionImpact:
    """The outcome of an impact with Coulomb friction.

    v: qdot+ (9,) (m/s, rad/s); rows: the ROWS indices of `impulses`, in
    eq. (5)'s layout (`walktune.contact.impact.impact`: unilateral rows,
    then no-slip rows, then the locked knees' rows); impulses (k,): N s
    (N m s for the knees), a sliding point's no-slip entry its friction
    impulse -mu s P_n,i; slip: per foot (right, left) 0 sticking (or not in
    the impact, or leaving the ground without a normal impulse), +1 / -1
    sliding forward / backward; consistent: whether
    the combination met every condition (module docstring); violation: how
    far it missed them, in m/s (impulses counted as the velocity they give
    the whole body's mass, M's x-x entry): 0 when consistent."""

    v: np.ndarray
    rows: tuple[int, ...]
    impulses: np.ndarray
    slip: tuple[int, int]
    consistent: bool
    violation: float


def _foot(i: int) -> int:
    return 0 if i < 2 else 1


def friction_impact(biped: Biped | None, q: ArrayLike, qdot_minus: ArrayLike, active: Iterable[str],
                    slope: float = 0.0, locked: Iterable[str] = (), *, mu: float,
                    model: tuple[np.ndarray, np.ndarray] | None = None) -> FrictionImpact:
    """Eq. (5) with Coulomb friction of coefficient mu (module docstring).

    q, qdot_minus: (9,); active, locked, slope, model: as
    `walktune.contact.impact.impact` (biped may be None when model is
    given). mu: > 0 (finite; math.inf is eq. (5) itself)."""
    names = parse_active(active)
    lock = parse_active(locked)
    if model is None:
        if biped is None:
            raise ValueError("friction_impact needs a biped or its model (M, A)")
        M = biped.mass_matrix(q)
        A_all, _ = biped.constraint_rows(q, qdot_minus, slope)
    else:
        M, A_all = model
    M, A_all = np.asarray(M, float), np.asarray(A_all, float)
    v_minus = np.asarray(qdot_minus, float)
    uni, slip_rows = active_rows([a for a in names if a not in lock])
    eq_knees = [8 + ("knee_r", "knee_l").index(k) for k in lock]
    rows = tuple(uni + slip_rows + eq_knees)
    solver = _Solver(M, A_all, v_minus, uni, slip_rows, eq_knees, mu)
    # 1. every foot sticking: eq. (5) as it is
    v0, lam0 = impact(biped, q, v_minus, names, slope, locked=lock, model=(M, A_all), return_impulse=True)  # type: ignore[arg-type]
    stuck = dict(zip(rows, lam0.tolist()))  # (Python floats: the same doubles, cheaper in `violation`'s sums)
    viol0 = solver.violation(v0, stuck, (0, 0))
    if viol0 == 0.0:
        return FrictionImpact(v0, rows, np.asarray(lam0, float), (0, 0), True, 0.0)
    best = (viol0, v0, stuck, (0, 0))
    feet = [f for f in (0, 1) if any(2 * f + k in uni for k in (0, 1))]
    first = {f: -1 if sum(stuck.get(4 + 2 * f + k, 0.0) for k in (0, 1)) > 0 else 1 for f in feet}
    options = [(0, first[f], -first[f]) if f in feet else (0,) for f in (0, 1)]
    combos = sorted((c for c in product(*options) if c != (0, 0)), key=lambda c: sum(s != 0 for s in c))
    for c in combos:
        slip = (int(c[0]), int(c[1]))
        v, lam, viol = solver.solve(slip)
        if viol == 0.0:
            return FrictionImpact(v, rows, np.array([lam.get(r, 0.0) for r in rows]), _loaded(slip, lam), True, 0.0)
        if viol < best[0]:
            best = (viol, v, lam, slip)
    viol, v, lam, slip = best
    return FrictionImpact(v, rows, np.array([lam.get(r, 0.0) for r in rows]), _loaded(slip, lam), False, float(viol))


_MAX = np.maximum.reduce


def _least(values: list[float]) -> tuple[float, int]:
    """(the least of values, the index of its first occurrence), as numpy's min and argmin of them give
    it (a NaN is the least, at its first occurrence; no values: (0.0, -1), which tests as no release)."""
    low, at = 0.0, -1
    for i, x in enumerate(values):
        if x != x:  # NaN
            return x, i
        if at < 0 or x < low:
            low, at = x, i
    return low, at


def _loaded(slip: tuple[int, int], lam: dict[int, float]) -> tuple[int, int]:
    """The slip signs of the feet that took a normal impulse (a foot leaving the ground without one is free: 0)."""
    pn = [sum(lam.get(i, 0.0) for i in (2 * f, 2 * f + 1)) for f in (0, 1)]
    return (slip[0] if pn[0] > IMPULSE_TOL else 0, slip[1] if pn[1] > IMPULSE_TOL else 0)


class _Solver:
    """The impact's linear algebra for one set of rows and a combination of foot states."""

    def __init__(self, M: np.ndarray, A: np.ndarray, v_minus: np.ndarray, uni: list[int], slip_rows: list[int],
                 eq_knees: list[int], mu: float):
        self.M, self.A, self.v, self.mu = M, A, v_minus, mu
        self._Minv: np.ndarray | None = None  # (`Minv`: only an impact that leaves eq. (5) needs it)
        #: the rows of A that `violation` and `solve` read one at a time (views)
        self._row = {r: A[r] for r in range(A.shape[0])}
        self.uni, self.slip_rows, self.eq_knees = uni, slip_rows, eq_knees
        self.w = 1.0 / float(M[0, 0])  # m/s per N s: an impulse as a velocity of the whole body
        #: per foot with a unilateral row: (foot, its unilateral rows, its no-slip rows), as `violation` reads them
        self._feet = tuple((f, pts, [r for r in slip_rows if _foot(r - 4) == f])
                           for f in (0, 1) for pts in ([i for i in (2 * f, 2 * f + 1) if i in uni],) if pts)
        self._scale = 1.0 + float(np.abs(v_minus).max())  # (`_held_solution`'s residual scale: v- alone)
        #: `_held_solution`'s results, per held set and the slip signs of its sliding points: the
        #: combinations share most of their sets (the active-set steps and the subset enumeration of
        #: one combination visit a set again, another combination with the same signs on that set's
        #: feet solves the same system); the same numbers as solving it again
        self._memo: dict[tuple[tuple[int, ...], tuple[int, ...]], tuple[np.ndarray, dict[int, float], float]] = {}

    @property
    def Minv(self) -> np.ndarray:
        """M^-1 (9, 9), computed on first use."""
        if self._Minv is None:
            self._Minv = np.linalg.inv(self.M)
        return self._Minv

    def solve(self, slip: tuple[int, int], max_iter: int = 12) -> tuple[np.ndarray, dict[int, float], float]:
        """(v+, impulses by row, violation) of the combination `slip` (per foot 0 stick, +-1 slide)."""
        A, mu = self.A, self.mu
        B = A.copy()
        for i in range(4):  # a sliding point's column: J_n,i - mu s J_t,i (eq. (7)'s friction column)
            s = slip[_foot(i)]
            if s and i in self.uni:
                B[i] = A[i] - mu * s * A[4 + i]
        held = [r for r in self.slip_rows if not slip[_foot(r - 4)]] + self.eq_knees
        uni = self.uni
        row = self._row
        keep = [True] * len(uni)
        for _ in range(max_iter):
            v, lam, res = self._held_solution(B, [u for u, k in zip(uni, keep) if k] + held, slip)
            low, at = _least([lam.get(u, 0.0) if k else 0.0 for u, k in zip(uni, keep)])
            if low < -IMPULSE_TOL:
                keep[at] = False
                continue
            low, at = _least([0.0 if k else float(row[u] @ v) for u, k in zip(uni, keep)])
            if low < -VELOCITY_TOL:
                keep[at] = True
                continue
            viol = self.violation(v, self._with_friction(lam, slip), slip) + res
            if viol == 0.0:
                return v, self._with_friction(lam, slip), 0.0
            break
        # every subset of the unilateral rows: the consistent one, else the least-violating
        best: tuple[float, np.ndarray, dict[int, float]] | None = None
        for mask in range(1 << len(uni)):
            kept = [u for j, u in enumerate(uni) if mask >> j & 1]
            v, lam, res = self._held_solution(B, kept + held, slip)
            full = self._with_friction(lam, slip)
            viol = self.violation(v, full, slip) + res
            if best is None or viol < best[0]:
                best = (viol, v, full)
            if viol == 0.0:
                break
        assert best is not None
        return best[1], best[2], best[0]

    def _held_solution(self, B: np.ndarray, S: list[int],
                       slip: tuple[int, int]) -> tuple[np.ndarray, dict[int, float], float]:
        """v+ = v- + M^-1 B_S^T P_S with A_S v+ = 0 (minimum-norm P_S), and the residual |A_S v+| (m/s)
        above VELOCITY_TOL (a set with no solution); B: the columns of the combination `slip` (`solve`).
        Solved once per set and signs of its sliding points (`_memo`; read-only results)."""
        key = (tuple(S), tuple([slip[i >> 1] for i in S if i < 4]))  # (i >> 1: `_foot` of a point row)
        got = self._memo.get(key)
        if got is None:
            got = self._memo[key] = self._solve_held(B, S)
        return got

    def _solve_held(self, B: np.ndarray, S: list[int]) -> tuple[np.ndarray, dict[int, float], float]:
        """`_held_solution` itself."""
        if not S:
            return self.v.copy(), {}, 0.0
        A_S = self.A[S]
        BT = B[S].T
        Minv = self.Minv
        K = A_S @ Minv @ BT
        P = lstsq_vector(K, -A_S @ self.v, rcond=1e-10)  # (np.linalg.lstsq's numbers)
        v = self.v + Minv @ (BT @ P)
        res = float(_MAX(np.abs(A_S @ v)))  # (what ndarray.max calls, without its wrapper)
        return v, dict(zip(S, P.tolist())), max(0.0, res - 1e-9 * self._scale)

    def _with_friction(self, lam: dict[int, float], slip: tuple[int, int]) -> dict[int, float]:
        """lam with each sliding point's friction impulse -mu s P_n,i on its no-slip row."""
        out = dict(lam)
        for r in self.slip_rows:
            s = slip[_foot(r - 4)]
            if s:
                out[r] = -self.mu * s * lam.get(r - 4, 0.0)
        return out

    def violation(self, v: np.ndarray, lam: dict[int, float], slip: tuple[int, int]) -> float:
        """How far v+ and the impulses lam (by row, the friction impulses on the sliding rows) miss the
        conditions of the module docstring, m/s; 0 when they meet them within IMPULSE_TOL and VELOCITY_TOL."""
        row, w, mu = self._row, self.w, self.mu
        viol = 0.0
        for u in self.uni:
            p = lam.get(u, 0.0)
            viol += w * max(0.0, -p - IMPULSE_TOL) + max(0.0, -float(row[u] @ v) - VELOCITY_TOL)
        for f, pts, rows in self._feet:
            pn = sum(lam.get(i, 0.0) for i in pts)
            s = slip[f]
            if s == 0:
                pt = sum(lam.get(r, 0.0) for r in rows)
                viol += w * max(0.0, abs(pt) - mu * pn - IMPULSE_TOL)
            elif pn > IMPULSE_TOL:
                i = pts[0] if lam.get(pts[0], 0.0) > IMPULSE_TOL or len(pts) == 1 else pts[1]
                viol += max(0.0, -s * float(row[4 + i] @ v) - VELOCITY_TOL)
        return viol
