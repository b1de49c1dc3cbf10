"""The terrain in the kernels: the profile's parameters and the contact
geometry of eq. (3) on it (CasADi).

The ground is described in the frame of the kernels' ground line (angle
gamma, P entry "slope": tangent t = (cos, sin), normal n = (-sin, cos)):
a point P has coordinates xi = t.P along the line and eta = n.P above it,
and the ground is eta = d(xi), the profile of `walktune.ground.terrain`
(d = 0 for flat and slope terrains):

    d(xi) = grade xi + sum_k H_k (1 + tanh((xi - X_k) rate)) / 2
            + sum_j a_j cos(k_j xi + phi_j).

The contact geometry of eq. (3) at a point with Jacobian J (r = 1 / sqrt(1 + d'^2)):

- gap (the guard, and the normal row's holonomic constraint):
  g = (eta - d(xi)) r, zero exactly on the ground, the normal distance to
  first order; its row A_n = dg/dq = r n^T J - r d' t^T J + (eta - d) r' t^T J
  (r' = dr/dxi), and Adot_n qdot = d(A_n) qdot / dt;
- no-slip row along the local tangent t_w = r (t + d' n): A_t = t_w^T J;
- the no-slip drift measured as (xi - xi_anchor) / r (the arc length to
  first order), so that Baumgarte's terms act on it at the rate of A_t qdot;
- the fall guards: the knees' gap as the contact points' (its sign is what
  counts), and the torso CoM's height above the ground point below it,
  eta - d(xi), unscaled: the torso is 1.2-1.3 m up, and over a step's steep
  ramp (d' up to H / (2 w), 5 for a 5 cm step) the scaled gap (eta - d) r
  would read a walking torso as below h_min (0.8 m).

On flat ground and straight slopes (d = 0: r = 1, every extra term an exact
zero) all of these are exactly the line's expressions, so the kernels give
today's numbers there.
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from walktune.ground.terrain import MAX_STEPS, N_FOURIER
from walktune.plant.symlinalg import spd_solve
from walktune.plant.terrain_params import N_TP, terrain_entries

__all__ = ["N_TP", "contact_geometry", "internal_forces", "profile", "terrain_entries"]

def profile(xi: Any, tp: Any) -> Any:
    """d(xi) (the module docstring's profile) of an SX xi and tp (N_TP,)."""
    grade = tp[0]
    hs, xs, rate = tp[1:1 + MAX_STEPS], tp[1 + MAX_STEPS:1 + 2 * MAX_STEPS], tp[1 + 2 * MAX_STEPS]
    o = 2 + 2 * MAX_STEPS
    a, k, ph = tp[o:o + N_FOURIER], tp[o + N_FOURIER:o + 2 * N_FOURIER], tp[o + 2 * N_FOURIER:o + 3 * N_FOURIER]
    d = grade * xi
    for i in range(MAX_STEPS):
        d += 0.5 * hs[i] * (1 + ca.tanh((xi - xs[i]) * rate))
    for j in range(N_FOURIER):
        d += a[j] * ca.cos(k[j] * xi + ph[j])
    return d


_D: ca.Function | None = None


def _d_function() -> ca.Function:
    """(d, d', d'', d''') of xi and tp, one SX function (inlined where it is called on SX)."""
    global _D
    if _D is None:
        xi = ca.SX.sym("xi")
        tp = ca.SX.sym("tp", N_TP)
        d = profile(xi, tp)
        d1 = ca.gradient(d, xi)
        d2 = ca.gradient(d1, xi)
        d3 = ca.gradient(d2, xi)
        _D = ca.Function("wt_profile", [xi, tp], [d, d1, d2, d3])
    return _D


def _height(P: Any, n: Any, t: Any, tp: Any) -> tuple[Any, ...]:
    """Gap and the profile's terms at a point P: (g, r, xi, eta, d, d', d'', d''')."""
    xi, eta = ca.dot(t, P), ca.dot(n, P)
    d, d1, d2, d3 = _d_function()(xi, tp)
    r = 1 / ca.sqrt(1 + d1 ** 2)
    return (eta - d) * r, r, xi, eta, d, d1, d2, d3


def contact_geometry(e: Any, slope: Any, tp: Any,
                     points: tuple[str, ...] = ("toe_r", "heel_r", "toe_l", "heel_l")) -> tuple[Any, ...]:
    """The terrain-following terms of eq. (3) for expressions `e`
    (`walktune.model.symbolic.Expressions`), line angle `slope` and profile
    parameters tp (SX, N_TP): (A (10, 9) ROWS order, Adot_qd (10,), gaps (6,)
    CONSTRAINTS order, tangential (4,) xi of the points, r (4,), fall (3,):
    the torso CoM's height above the ground below it, eta - d(xi), and the
    gaps of the two knees). The knee rows are e's."""
    q, qd = e.q, e.qd
    n = ca.vertcat(-ca.sin(slope), ca.cos(slope))
    t = ca.vertcat(ca.cos(slope), ca.sin(slope))
    normal_rows, tan_rows, normal_b, tan_b, gaps, tang, rs = [], [], [], [], [], [], []
    for name in points:
        P = e.points[name]
        J = ca.jacobian(P, q)
        acc = ca.jacobian(J @ qd, q) @ qd            # the point's acceleration at qdd = 0
        nJ, tJ = n.T @ J, t.T @ J
        g, r, xi, eta, d, d1, d2, d3 = _height(P, n, t, tp)
        r1 = -r ** 3 * d1 * d2                        # dr/dxi
        r2 = -3 * r ** 2 * r1 * d1 * d2 - r ** 3 * (d2 ** 2 + d1 * d3)
        xd, ed = tJ @ qd, nJ @ qd                     # xi and eta rates
        xa, ea = ca.dot(t, acc), ca.dot(n, acc)       # their accelerations at qdd = 0
        # g = (eta - d) r: its gradient, and the qdd-free part of its second derivative
        normal_rows.append(r * nJ + (-r * d1 + (eta - d) * r1) * tJ)
        normal_b.append(r * (ea - d2 * xd ** 2 - d1 * xa) + 2 * r1 * xd * (ed - d1 * xd)
                        + (eta - d) * (r2 * xd ** 2 + r1 * xa))
        # the velocity along the tangent r (1, d'): r (xi_dot + d' eta_dot)
        tan_rows.append(r * tJ + r * d1 * nJ)
        tan_b.append(r * (xa + d2 * xd * ed + d1 * ea) + r1 * xd * (xd + d1 * ed))
        gaps.append(g)
        tang.append(xi)
        rs.append(r)
    A = ca.vertcat(*normal_rows, *tan_rows, e.A[8:10, :])
    Adq = ca.vertcat(*normal_b, *tan_b, 0, 0)
    gaps = ca.vertcat(*gaps, e.gaps[4:6])
    eta, d = _height(e.points["com"], n, t, tp)[3:5]  # the torso: its height above the ground below it
    fall = ca.vertcat(eta - d, *(_height(e.points[k], n, t, tp)[0] for k in ("knee_r", "knee_l")))
    return A, Adq, gaps, ca.vertcat(*tang), ca.vertcat(*rs), fall


def internal_forces(A: Any, f: Any, Epinv: np.ndarray) -> Any:
    """Columns (6, 8) spanning the joint torques u whose E u is a contact
    force with zero net force and moment on the biped (internal forces), for
    any contact geometry: u = E^+ A_c^T lam with lam in the null space of the
    net wrench K = B^T A_c^T (B: the rigid motions x, y and a rotation of
    every segment about the torso CoM), restricted to the active contact
    rows f[0:8]; lam spans it through the projector D - K^T (K K^T)^-1 K.
    Zero with fewer than three active contact rows (no internal force: one
    point, or none). On a line this spans the same space as the explicit
    tangential pairs and normal triads of `walktune.sim.kernels`."""
    fc = f[0:8]
    Ac = A[0:8, :]
    K = ca.vertcat(Ac[:, 0].T, Ac[:, 1].T, ca.sum2(Ac[:, 2:]).T) * ca.repmat(fc.T, 3, 1)  # (3, 8)
    gate = ca.if_else(ca.sum1(fc) > 2.5, 1, 0)
    G3 = K @ K.T + (1 - gate) * ca.SX.eye(3)
    lam = ca.diag(fc) - K.T @ spd_solve(G3, K)
    return gate * (ca.DM(Epinv) @ (Ac.T @ lam))
