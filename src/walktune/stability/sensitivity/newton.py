"""Newton's fixed point of the stride map with its exact Jacobian
(`exact_linearization`, `find_fixed_point_exact`).

The same iteration as `walktune.stability.fixed_point.find_fixed_point`
(`newton_search`: solve (DP - I) dz = -(P(z) - z), the step halved while it
does not reduce the residual), with DP from `walktune.stability.sensitivity.stride.stride_jacobian`:
one traced rollout gives both P(z) and DP(z), so an iterate costs one
rollout and its replay instead of 2 dim + 1 rollouts, and the Jacobian at
the converged z is the one of the last iterate (no extra rollouts). The
linearization's h is 0.0 (no finite-difference step). A Floquet analysis
keeps the DP of a last step below `REUSE_STEP` (one replay fewer); a caller
that needs DP alone may skip the rollout confirming a step below the
tolerance (`find_fixed_point_exact(confirm=False)`).
"""
from __future__ import annotations

import math

import numpy as np

from walktune.errors import SimulationError
from walktune.stability.sensitivity.saltation import GrazingEvent
from walktune.stability.sensitivity.stride import StrideJacobian, crossing, stride_jacobian
from walktune.stability.fixed_point import FixedPoint, Linearization, NewtonStep, newton_direction, newton_search
from walktune.stability.return_map import Crossing

__all__ = ["REUSE_STEP", "exact_jacobian", "exact_linearization", "find_fixed_point_exact"]

#: the reuse_step of `find_fixed_point_exact` for a Floquet analysis (`walktune.stability.analysis`; reduced units): a last Newton step shorter than this
#: keeps the DP it was solved with. DP changes with z by |A(z) - A(z')| <= 1.3 |z - z'| x max |A| on the
#: benchmark's gaits (measured between Newton's iterates, docs/exact-derivatives.md), so the kept DP is within
#: 1.3e-7 x max |A| of the one at the returned z: below the 1e-6 of the finite-difference oracle's agreement.
REUSE_STEP = 1e-7


def exact_linearization(P, z, *, kernels: str = "lanes", period: float | None = None,
                        traced=None) -> Linearization:
    """DP and d indicators / dz at z, exactly (`stride_jacobian`, on `kernels`); h = 0.0. A
    rollout without the crossing, or a grazing event, gives ok = False with the reason. period: the
    expected stride time, s (None: the map's guess; it sets the traced rollout's length only). traced: z's
    traced rollout from `stride.traced_crossing` (replayed, no rollout here)."""
    return exact_jacobian(P, z, kernels=kernels, period=period, traced=traced)[0]


def exact_jacobian(P, z, *, kernels: str = "lanes", period: float | None = None,
                   traced=None) -> tuple[Linearization, StrideJacobian | None]:
    """`exact_linearization`'s Linearization at z and the `StrideJacobian` it was taken from (its events' times
    and time derivatives: `score_point`'s rule reads them), None when the linearization is not ok for want
    of one (no crossing, a grazing event)."""
    z = np.asarray(z, float)
    n = len(z)
    try:
        J = stride_jacobian(P, z, kernels=kernels, period=period, traced=traced)
    except (SimulationError, GrazingEvent) as exc:
        c = P(z)
        return Linearization(z, np.full((n, n), np.nan), np.full((3, n), np.nan), 0.0, False, c, str(exc)), None
    assert J.C is not None  # stride_jacobian always fills it
    return Linearization(z, J.A, J.C, 0.0, bool(J.crossing.ok), J.crossing, J.crossing.reason), J


class _Predicted(Exception):
    """`find_fixed_point_exact(confirm=False)`: Newton's next step is below the tolerance (its fields: the
    stepped z, the DP and crossing of the iterate it starts from, the predicted residual)."""

    def __init__(self, z: np.ndarray, lin: Linearization, c: Crossing, residual: float):
        super().__init__("a converged step")
        self.z, self.lin, self.c, self.residual = z, lin, c, residual


def find_fixed_point_exact(P, z0, *, tol: float = 1e-10, max_iter: int = 12, reuse_step: float = 0.0,
                           kernels: str = "lanes", confirm: bool = True,
                           first: Linearization | None = None) -> FixedPoint:
    """Newton-Raphson on P(z) - z from z0 with the exact DP (module docstring; the iteration:
    `walktune.stability.fixed_point.newton_search`).

    reuse_step: a Newton step shorter than this keeps the DP of the iterate
    it started from (taken that close to the new z: its entries are off by
    O(reuse_step); `REUSE_STEP`: to well within the finite-difference
    oracle's 1e-6) and checks the new z with a plain rollout, which saves a
    replay; 0 (the default, which central differences of DP need): DP is
    always the one at the returned z.
    kernels: the tangent kernels (`walktune.stability.sensitivity.plant.KERNELS`).
    Each rollout after the first is as long as the last crossing's stride
    time and a little more (`stride._durations`: the same strides, to the bit).

    confirm=False: after a full exact step, when the next Newton step dz is
    shorter than both tol and reuse_step (so its DP would be kept) and the
    residual's last ratio predicts r_k (r_k / r_k-1) <= tol / 10 for z + dz
    (a linear-rate bound, above Newton's quadratic r_k+1 ~ K r_k^2), the
    search ends at z + dz without its confirming rollout: the same DP as
    with the rollout, `FixedPoint.residual` (and the history's last entry)
    the predicted bound, period, indicators and crossing those of the
    iterate z (off by O(|dz|) < tol). What a caller that needs only DP (a
    study's floquet_max score) can take; the map's own residual noise (about
    1e-11, event location) must be well below tol.

    first: z0's exact linearization when the caller has it already (`exact_linearization(P, z0)`: the
    same search, one traced rollout and its replay fewer; `score_point.score_fixed_point`'s fallback)."""
    z = np.asarray(z0, float).copy()
    if first is None:
        first = exact_linearization(P, z, kernels=kernels)
    c = first.center
    if not c.ok:
        return FixedPoint(False, z, math.inf, 0, math.nan, {}, None, (), f"no crossing from the initial guess: {c.reason}",
                          c)

    def short(dz: np.ndarray) -> bool:
        return float(np.linalg.norm(dz)) < reuse_step

    def derivative(z: np.ndarray, c: Crossing, last: NewtonStep | None) -> Linearization:
        """DP at z: z0's, the one traced with a full step's crossing, the last one after a short step,
        else one more traced rollout and its replay (after a halved step)."""
        if last is None:
            return first
        if last.kept is not None:
            return last.kept
        return last.lin if short(last.dz) else exact_linearization(P, z, kernels=kernels, period=c.period)

    def cross(zn: np.ndarray, lam: float, dz: np.ndarray) -> tuple[Crossing, Linearization | None]:
        """The full step's crossing comes with its exact DP (one replay); a halved or short one: P only
        (`stride.crossing`: P(zn) from a rollout of about the last stride time)."""
        period = last_period[-1]
        ln = exact_linearization(P, zn, kernels=kernels, period=period) if lam == 1.0 and not short(dz) else None
        cn = ln.center if ln is not None else crossing(P, zn, period=period)
        if cn.ok and lam == 1.0:
            last_period.append(cn.period)
        return cn, ln

    last_period = [c.period]  # the stride time of the last full step's crossing (the next rollouts' length)
    residuals: list[float] = []  # |P(z) - z| at each iteration's z

    def iterate(z: np.ndarray, c: Crossing, last: NewtonStep | None) -> Linearization:
        """An iteration's DP (`derivative`); with confirm=False, raises _Predicted when the step it gives is below
        the tolerance (docstring)."""
        lin = derivative(z, c, last)
        residuals.append(float(np.linalg.norm(c.z - z)))
        if confirm or last is None or last.lam != 1.0 or not lin.ok:
            return lin
        dz, _ = newton_direction(lin.A, c.z - z)
        predicted = residuals[-1] * residuals[-1] / residuals[-2]
        if dz is not None and float(np.linalg.norm(dz)) < min(tol, reuse_step) and predicted <= 0.1 * tol:
            raise _Predicted(z + dz, lin, c, predicted)
        return lin

    try:
        run = newton_search(z, c, tol=tol, max_iter=max_iter, derivative=iterate, cross=cross)
    except _Predicted as stop:
        return FixedPoint(True, stop.z, stop.residual, len(residuals), stop.c.period, dict(stop.c.indicators),
                          stop.lin, (*residuals, stop.residual), "", stop.c)
    lin = run.failed if run.failed is not None else derivative(run.z, run.crossing, run.last)
    c = run.crossing
    return FixedPoint(run.history[-1] <= tol, run.z, run.history[-1], run.iterations, c.period, dict(c.indicators),
                      lin if lin.ok else None, run.history, run.reason, c)
