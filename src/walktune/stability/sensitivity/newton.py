"""Newton's fixed point of the stride map with its exact Jacobian
(`exact_linearization`, `find_fixed_point_exact`).

The same iteration as `walktune.stability.fixed_point.find_fixed_point`
(`newton_search`: solve (DP - I) dz = -(P(z) - z), the step halved while it
does not reduce the residual), with DP from `walktune.stability.sensitivity.stride.stride_jacobian`:
one traced rollout gives both P(z) and DP(z), so an iterate costs one
rollout and its replay instead of 2 dim + 1 rollouts, and the Jacobian at
the converged z is the one of the last iterate (no extra rollouts). The
linearization's h is 0.0 (no finite-difference step).
"""
from __future__ import annotations

import math

import numpy as np

from walktune.errors import SimulationError
from walktune.stability.sensitivity.saltation import GrazingEvent
from walktune.stability.sensitivity.stride import stride_jacobian
from walktune.stability.fixed_point import FixedPoint, Linearization, NewtonStep, newton_search
from walktune.stability.return_map import Crossing

__all__ = ["exact_linearization", "find_fixed_point_exact"]


def exact_linearization(P, z, *, kernels: str = "lanes") -> Linearization:
    """DP and d indicators / dz at z, exactly (`stride_jacobian`, on `kernels`); h = 0.0. A
    rollout without the crossing, or a grazing event, gives ok = False with the reason."""
    z = np.asarray(z, float)
    n = len(z)
    try:
        J = stride_jacobian(P, z, kernels=kernels)
    except (SimulationError, GrazingEvent) as exc:
        c = P(z)
        return Linearization(z, np.full((n, n), np.nan), np.full((3, n), np.nan), 0.0, False, c, str(exc))
    assert J.C is not None  # stride_jacobian always fills it
    return Linearization(z, J.A, J.C, 0.0, bool(J.crossing.ok), J.crossing, J.crossing.reason)


def find_fixed_point_exact(P, z0, *, tol: float = 1e-10, max_iter: int = 12, reuse_step: float = 0.0,
                           kernels: str = "lanes") -> FixedPoint:
    """Newton-Raphson on P(z) - z from z0 with the exact DP (module docstring; the iteration:
    `walktune.stability.fixed_point.newton_search`).

    reuse_step: a Newton step shorter than this keeps the DP of the iterate
    it started from (taken that close to the new z: its entries are off by
    O(reuse_step)) and checks the new z with a plain rollout, which saves a
    replay; 0 (the default): DP is always the one at the returned z.
    kernels: the tangent kernels (`walktune.stability.sensitivity.plant.KERNELS`)."""
    z = np.asarray(z0, float).copy()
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
        return last.lin if short(last.dz) else exact_linearization(P, z, kernels=kernels)

    def cross(zn: np.ndarray, lam: float, dz: np.ndarray) -> tuple[Crossing, Linearization | None]:
        """The full step's crossing comes with its exact DP (one replay); a halved or short one: P only."""
        ln = exact_linearization(P, zn, kernels=kernels) if lam == 1.0 and not short(dz) else None
        return (ln.center if ln is not None else P(zn)), ln

    run = newton_search(z, c, tol=tol, max_iter=max_iter, derivative=derivative, cross=cross)
    lin = run.failed if run.failed is not None else derivative(run.z, run.crossing, run.last)
    c = run.crossing
    return FixedPoint(run.history[-1] <= tol, run.z, run.history[-1], run.iterations, c.period, dict(c.indicators),
                      lin if lin.ok else None, run.history, run.reason, c)
