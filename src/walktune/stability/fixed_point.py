"""Fixed point z* = P(z*) of a return map: Newton-Raphson with a
finite-difference Jacobian (`jacobian`, `find_fixed_point`).

Generic: works on any `walktune.stability.return_map.ReturnMap`. The
Jacobian DP is taken by central differences in the reduced coordinates,
column j from P(z* +- h e_j); because the map's reduced coordinates
re-solve the dependent ones (`coordinates.ReducedCoordinates.full`),
every perturbed state stays on the constraint manifold and on the section.
The Newton step solves (DP - I) dz = -(P(z) - z).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from walktune.stability.return_map import INDICATORS, Crossing

__all__ = ["DEFAULT_FD_STEP", "FixedPoint", "Linearization", "NewtonRun", "NewtonStep", "indicators_of", "jacobian",
           "find_fixed_point", "newton_direction", "newton_search", "damped_step"]

#: Default finite-difference step in the reduced coordinates (rad, rad/s):
#: small against the state (truncation O(h^2)), large against the
#: simulator's event-location noise (about 1e-11 in time).
DEFAULT_FD_STEP = 1e-5


@dataclass(frozen=True)
class Linearization:
    """DP (dim, dim) at z (dim,), C (len(INDICATORS), dim): d indicators / dz
    of the crossing; h: the FD step; ok: every perturbed crossing reached
    the section; center: P(z)."""

    z: np.ndarray
    A: np.ndarray
    C: np.ndarray
    h: float
    ok: bool
    center: Crossing
    reason: str = ""


def indicators_of(c: Crossing) -> np.ndarray:
    """The crossing's gait indicators (INDICATORS order), NaN where missing."""
    return np.array([c.indicators.get(k, math.nan) for k in INDICATORS], float)


def jacobian(P, z, *, h: float = DEFAULT_FD_STEP, center: Crossing | None = None) -> Linearization:
    """Central-difference Jacobian of P at z (module docstring). 2 dim + 1 calls."""
    z = np.asarray(z, float)
    n = len(z)
    c0 = center if center is not None else P(z)
    A = np.full((n, n), np.nan)
    C = np.full((len(INDICATORS), n), np.nan)
    for j in range(n):
        dz = np.zeros(n)
        dz[j] = h
        cp, cm = P(z + dz), P(z - dz)
        if not (cp.ok and cm.ok):
            why = cp.reason if not cp.ok else cm.reason
            return Linearization(z, A, C, h, False, c0, f"perturbed crossing {j}: {why}")
        A[:, j] = (cp.z - cm.z) / (2 * h)
        C[:, j] = (indicators_of(cp) - indicators_of(cm)) / (2 * h)
    return Linearization(z, A, C, h, bool(c0.ok), c0, c0.reason)


@dataclass(frozen=True)
class FixedPoint:
    """Result of `find_fixed_point`.

    converged: |P(z) - z| <= tol; z: (dim,) the best iterate; residual:
    |P(z) - z| (2-norm, reduced units); iterations: Newton steps taken;
    period: s; indicators: of the crossing P(z) (step_length m, step_time s,
    torso_angle rad); linearization: DP at the final z (None if not
    reached); history: residual per iterate; reason: why not converged."""

    converged: bool
    z: np.ndarray
    residual: float
    iterations: int
    period: float
    indicators: dict
    linearization: Linearization | None
    history: tuple[float, ...] = field(default=())
    reason: str = ""
    crossing: Crossing | None = None


@dataclass(frozen=True)
class NewtonStep:
    """One accepted step of `newton_search`: the DP it was solved with (`Linearization`, at the iterate
    it started from), its direction dz (dim,), the damping lam of `damped_step` and what `cross` kept with
    the new iterate's crossing."""

    lin: Linearization
    dz: np.ndarray
    lam: float
    kept: Any


@dataclass(frozen=True)
class NewtonRun:
    """What `newton_search` ends with: the last iterate z (dim,) and its crossing, the residual history,
    the steps taken, why it stopped short ('' when converged), failed: the DP of an iteration at z that
    stopped the search (not ok, or DP - I singular, or no damped step reduced the residual; None: the
    search ended after a step), and last: the last accepted step (None: none taken)."""

    z: np.ndarray
    crossing: Crossing
    history: tuple[float, ...]
    iterations: int
    reason: str
    failed: Linearization | None
    last: NewtonStep | None


def newton_search(z: np.ndarray, c: Crossing, *, tol: float, max_iter: int,
                  derivative: Callable[[np.ndarray, Crossing, NewtonStep | None], Linearization],
                  cross: Callable[[np.ndarray, float, np.ndarray], tuple[Crossing, Any]]) -> NewtonRun:
    """The Newton-Raphson iteration on F(z) = P(z) - z of both fixed-point searches (this module's, and the
    exact one, `walktune.stability.sensitivity.newton`), from z with its crossing c (ok).

    Each iteration takes DP at z from derivative(z, crossing, the last step or None), solves
    (DP - I) dz = -F (`newton_direction`) and steps by `damped_step`, whose crossings come from
    cross(zn, lam, dz) -> (crossing, kept). Stops when |F| <= tol, after max_iter steps, or when DP is not
    ok, DP - I is singular or no damped step reduces |F| (`NewtonRun.reason`)."""
    r = c.z - z
    hist = [float(np.linalg.norm(r))]
    it, reason = 0, ""
    failed: Linearization | None = None
    last: NewtonStep | None = None
    while hist[-1] > tol and it < max_iter:
        lin = derivative(z, c, last)
        failed = lin
        if not lin.ok:
            reason = lin.reason
            break
        dz, reason = newton_direction(lin.A, r)
        if dz is None:
            break
        along: np.ndarray = dz  # the direction cross is told (called within this iteration only)
        step = damped_step(z, along, hist[-1], lambda zn, lam: cross(zn, lam, along))
        it += 1
        if step is None:
            reason = "Newton step does not reduce the residual"
            break
        lam, z, c, kept = step
        r = c.z - z
        hist.append(float(np.linalg.norm(r)))
        last, failed = NewtonStep(lin, dz, lam, kept), None
    if hist[-1] > tol and not reason:
        reason = f"residual {hist[-1]:.3g} > {tol:g} after {it} iterations"
    return NewtonRun(z, c, tuple(hist), it, reason, failed, last)


def find_fixed_point(P, z0, *, tol: float = 1e-10, max_iter: int = 12, h: float = DEFAULT_FD_STEP,
                     linearize: bool = True, reuse_step: float = 0.0) -> FixedPoint:
    """Newton-Raphson on F(z) = P(z) - z from z0 (dim,) (`newton_search`).

    Each iteration takes a central-difference DP (2 dim calls of P); the step
    is halved (at most 6 times) while it does not reduce |F|. Stops when
    |F| <= tol, after max_iter steps, or when P fails. With linearize, DP is
    (re)computed at the final z (the Floquet matrix), unless the last Newton
    step was shorter than reuse_step: then the last iteration's DP (taken that
    close to z*, so its multipliers are off by O(reuse_step)) is kept, which
    halves the cost of a quick floquet_max (the studies' scores)."""
    z = np.asarray(z0, float).copy()
    c = P(z)
    if not c.ok:
        return FixedPoint(False, z, math.inf, 0, math.nan, {}, None, (), f"no crossing from the initial guess: {c.reason}", c)
    run = newton_search(z, c, tol=tol, max_iter=max_iter,
                        derivative=lambda z, c, last: jacobian(P, z, h=h, center=c),
                        cross=lambda zn, lam, dz: (P(zn), None))
    z, c, lin, last = run.z, run.crossing, run.failed, run.last
    if linearize and lin is None and last is not None and np.linalg.norm(last.lam * last.dz) < reuse_step:
        lin = last.lin
    elif linearize and lin is None and c.ok:
        lin = jacobian(P, z, h=h, center=c)
    return FixedPoint(run.history[-1] <= tol, z, run.history[-1], run.iterations, c.period, dict(c.indicators), lin,
                      run.history, run.reason, c)


def damped_step(z: np.ndarray, dz: np.ndarray, residual: float, cross: Callable[[np.ndarray, float], tuple[Any, Any]]
                ) -> tuple[float, np.ndarray, Crossing, Any] | None:
    """The damped Newton step of the fixed-point searches: z + lam dz for lam = 1, 1/2, .., 1/64, the first
    whose crossing is ok and has |P(z) - z| < residual. cross(zn, lam) -> (the crossing of zn, anything the
    caller keeps with it). Returns (lam, zn, crossing, kept), or None when no lam reduces the residual."""
    lam = 1.0
    for _ in range(7):
        zn = z + lam * dz
        cn, kept = cross(zn, lam)
        if cn.ok and np.linalg.norm(cn.z - zn) < residual:
            return lam, zn, cn, kept
        lam *= 0.5
    return None


def newton_direction(A: np.ndarray, r: np.ndarray) -> tuple[np.ndarray | None, str]:
    """Newton's step dz of P(z) - z = 0 from the return map's Jacobian A (dim, dim) and the residual
    r = P(z) - z (dim,): (A - I) dz = -r; (None, why) when A - I is singular."""
    try:
        return np.linalg.solve(A - np.eye(len(r)), -r), ""
    except np.linalg.LinAlgError:
        return None, "DP - I is singular (a multiplier at 1)"
