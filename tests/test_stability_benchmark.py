"""The generic return-map code on another model: Garcia, Chatterjee, Ruina &
Coleman (1998), "The simplest walking model", at slope gamma = 0.009 rad.

Reference values (independent of this code):
- fixed point: Bhounsule's simplestwalker.m (the companion code of P. A.
  Bhounsule, "Numerical accuracy of two benchmark models of walking: the
  rimless spoked wheel and the simplest walker", Dynamics of Continuous,
  Discrete and Impulsive Systems B 21 (2014) 137-148), whose comment gives
  zstar = [0.200310900563820, -0.199832473025474, 0.400621801127640,
  -0.015822999949030] (q1, u1, q2, u2 right after heel strike) for the
  stable root at gam = 0.009;
- eigenvalues: Garcia et al. (1998) print -0.191 +- 0.556i for the long
  period-one gait at gamma = 0.009; Bhounsule (2014) recomputes them to 12
  digits by integrating the variational equations (the monodromy matrix,
  `monodromy` in simplestwalker.m). Here they are checked against that
  method, implemented independently below (variational equations through
  the flow, the saltation correction at the collision), not only against FD.

The model (simplestwalker.m's equations, massless feet, beta = 0, g = l = 1):
q1'' = sin(q1 - gam); q2'' = sin(q1 - gam) + u1^2 sin q2 - cos(q1 - gam) sin q2;
collision q2 - 2 q1 = 0 (q2 < -0.05: no scuffing near mid-swing); heel
strike (q1, u1, q2, u2) -> (-q1, cos(2 q1) u1, -2 q1, cos(2 q1)(1 - cos 2 q1) u1).
The reduced coordinates are (q1, u1) after heel strike (q2 = 2 q1 and u2 =
u1 (1 - cos 2 q1) there), like the biped's: the section fixes the rest.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from walktune.stability.fixed_point import find_fixed_point, jacobian
from walktune.stability.floquet import floquet
from walktune.stability.return_map import Crossing

GAM = 0.009
BHOUNSULE_ZSTAR = (0.200310900563820, -0.199832473025474)  # simplestwalker.m (Bhounsule 2014)
GARCIA_EIG = complex(-0.191, 0.556)                         # Garcia et al. (1998), 3 digits


def _f(t, x):
    q1, u1, q2, u2 = x[:4]
    s = math.sin(q1 - GAM)
    return [u1, s, u2, s + u1 * u1 * math.sin(q2) - math.cos(q1 - GAM) * math.sin(q2)]


def _collision(t, x):
    return x[2] - 2 * x[0] if x[2] < -0.05 else 1.0


_collision.terminal = True
_collision.direction = 1


def _strike(x):
    r1, v1 = x[0], x[1]
    c = math.cos(2 * r1)
    return np.array([-r1, c * v1, -2 * r1, c * (1 - c) * v1])


class SimplestWalker:
    """The stride map of the simplest walker in (q1, u1) after heel strike."""

    names = ("q1", "u1")

    def full(self, z):
        return np.array([z[0], z[1], 2 * z[0], z[1] * (1 - math.cos(2 * z[0]))])

    def __call__(self, z, disturbance=None):
        sol = solve_ivp(_f, (0, 6), self.full(z), method="DOP853", rtol=1e-13, atol=1e-13, events=_collision)
        if not sol.t_events[0].size:
            return Crossing(False, np.full(2, np.nan), reason="no heel strike")
        xp = _strike(sol.y_events[0][0])
        return Crossing(True, xp[:2], float(sol.t_events[0][0]), {"step_time": float(sol.t_events[0][0])})


def _variational_jacobian(z):
    """d(q1+, u1+)/d(q1, u1) by the variational equations and the saltation
    matrix at the collision (Bhounsule's `monodromy`), projected on the
    reduced coordinates through the chart `full`."""
    w = SimplestWalker()

    def rhs(t, y):
        x = y[:4]
        F = y[4:].reshape(4, 4)
        q1, u1, q2 = x[0], x[1], x[2]
        c1, s1 = math.cos(q1 - GAM), math.sin(q1 - GAM)
        D = np.array([[0, 1, 0, 0], [c1, 0, 0, 0], [0, 0, 0, 1],
                      [c1 + s1 * math.sin(q2), 2 * u1 * math.sin(q2), u1 * u1 * math.cos(q2) - c1 * math.cos(q2), 0]])
        return np.r_[_f(t, x), (D @ F).ravel()]

    def ev(t, y):
        return _collision(t, y[:4])

    ev.terminal, ev.direction = True, 1
    sol = solve_ivp(rhs, (0, 6), np.r_[w.full(z), np.eye(4).ravel()], method="DOP853", rtol=1e-13, atol=1e-13,
                    events=ev)
    y = sol.y_events[0][0]
    x, F = y[:4], y[4:].reshape(4, 4)
    r1, v1 = x[0], x[1]
    c, s = math.cos(2 * r1), math.sin(2 * r1)
    G = np.array([[-1, 0, 0, 0], [-2 * s * v1, c, 0, 0], [-2, 0, 0, 0],
                  [(2 * c - 1) * v1 * 2 * s, c * (1 - c), 0, 0]])
    f = np.array(_f(0, x))
    hx = np.array([-2.0, 0, 1, 0])
    J4 = (G - np.outer(G @ f, hx) / (hx @ f)) @ F   # saltation: the collision time moves with the state
    dfull = np.array([[1, 0], [0, 1], [2, 0], [2 * z[1] * math.sin(2 * z[0]), 1 - math.cos(2 * z[0])]])
    return (J4 @ dfull)[:2]


def test_fixed_point_matches_bhounsule():
    fp = find_fixed_point(SimplestWalker(), np.array([0.2, -0.2]), tol=1e-12)
    assert fp.converged and fp.residual < 1e-12
    assert fp.z == pytest.approx(BHOUNSULE_ZSTAR, abs=1e-9)
    assert fp.period == pytest.approx(3.882, abs=1e-3)   # simplestwalker.m: t = 3.882


def test_multipliers_match_variational_equations_and_garcia():
    P = SimplestWalker()
    fp = find_fixed_point(P, np.array([0.2, -0.2]), tol=1e-12)
    fl = floquet(P, fp.z, h=1e-5)
    mu_var = np.sort_complex(np.linalg.eigvals(_variational_jacobian(fp.z)))
    mu_fd = np.sort_complex(fl.multipliers)
    assert np.max(np.abs(mu_fd - mu_var)) < 1e-6            # FD against the variational method
    assert abs(mu_fd[1] - GARCIA_EIG) < 2e-3                 # the paper's three digits
    assert fl.step_change is not None and fl.step_change < 1e-6
    assert fl.floquet_max == pytest.approx(abs(mu_var[0]), abs=1e-6)
    assert fl.multipliers[0].imag != 0 and abs(fl.multipliers[0]) >= abs(fl.multipliers[1]) - 1e-15


def test_jacobian_is_central_difference():
    P = SimplestWalker()
    z = np.array(BHOUNSULE_ZSTAR)
    lin = jacobian(P, z, h=1e-5)
    assert lin.ok and lin.A.shape == (2, 2)
    A = _variational_jacobian(z)
    assert np.max(np.abs(lin.A - A)) < 1e-6 * np.max(np.abs(A))   # |A| ~ 7: O(h^2) + integrator noise / h
