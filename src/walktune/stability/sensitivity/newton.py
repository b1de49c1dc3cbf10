"""Newton's fixed point of the stride map with its exact Jacobian
(`exact_linearization`, `find_fixed_point_exact`).

The same iteration as `walktune.stability.fixed_point.find_fixed_point`
(solve (DP - I) dz = -(P(z) - z), the step halved while it does not reduce
the residual), with DP from `walktune.stability.sensitivity.stride.stride_jacobian`:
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
from walktune.stability.fixed_point import FixedPoint, Linearization, damped_step, newton_direction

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
    """Newton-Raphson on P(z) - z from z0 with the exact DP (module docstring).

    reuse_step: a Newton step shorter than this keeps the DP of the iterate
    it started from (taken that close to the new z: its entries are off by
    O(reuse_step)) and checks the new z with a plain rollout, which saves a
    replay; 0 (the default): DP is always the one at the returned z.
    kernels: the tangent kernels (`walktune.stability.sensitivity.plant.KERNELS`)."""
    z = np.asarray(z0, float).copy()
    lin = exact_linearization(P, z, kernels=kernels)
    c = lin.center
    if not c.ok:
        return FixedPoint(False, z, math.inf, 0, math.nan, {}, None, (), f"no crossing from the initial guess: {c.reason}",
                          c)
    r = c.z - z
    hist = [float(np.linalg.norm(r))]
    it, reason = 0, ""
    while hist[-1] > tol and it < max_iter:
        if not lin.ok:
            reason = lin.reason
            break
        dz, reason = newton_direction(lin.A, r)
        if dz is None:
            break
        small = float(np.linalg.norm(dz)) < reuse_step

        def cross(zn: np.ndarray, lam: float, small: bool = small) -> tuple[object, Linearization | None]:
            """The full step's crossing comes with its exact DP (one replay); a halved or short one: P only."""
            ln = exact_linearization(P, zn, kernels=kernels) if lam == 1.0 and not small else None
            return (ln.center if ln is not None else P(zn)), ln

        step = damped_step(z, dz, hist[-1], cross)
        it += 1
        if step is None:
            reason = "Newton step does not reduce the residual"
            break
        _, z, c, ln = step
        r = c.z - z
        if ln is not None:
            lin = ln
        elif not small:
            lin = exact_linearization(P, z, kernels=kernels)
        hist.append(float(np.linalg.norm(r)))
    converged = hist[-1] <= tol
    if not converged and not reason:
        reason = f"residual {hist[-1]:.3g} > {tol:g} after {it} iterations"
    return FixedPoint(converged, z, hist[-1], it, c.period, dict(c.indicators), lin if lin.ok else None, tuple(hist),
                      reason, c)
