"""A test-only block on a slope, driven by the plant's Coulomb friction.

A rigid block (mass m, two contact points at its bottom corners, as a
foot's toe and heel) on the straight ground line at angle `slope`, with
the plant's own friction pieces: eq. (7) with the slipping foot's friction
columns (`walktune.plant.friction.friction_acceleration_function`), the
stick/slip guards and aux (`friction_terms`), the choice of stick or slip
(`walktune.sim.friction`) and the simulator's event location
(`walktune.sim.guards.locate`). Its closed forms: it stays put when
tan(slope) <= mu and slides down with the acceleration
g (sin a - mu cos a) otherwise; started sliding below atan(mu) it stops
where its speed reaches zero, after v0^2 / (2 g (mu cos a - sin a)).

The block lives in the first three of the plant's nine coordinates
(x, y, orientation; the other six are decoupled unit masses at rest) and
its two corners in the rows of toe_r and heel_r (ROWS order), so the
functions see the biped's shapes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from walktune.plant.acceleration import row_flags
from walktune.plant.friction import friction_acceleration_function, friction_terms
from walktune.plant.layout import AUX, GUARDS
from walktune.plant.mode import Mode
from walktune.sim import guards as G
from walktune.sim.friction import friction_violation, slip_options

__all__ = ["Block", "BlockRun"]

_NG = GUARDS.size
_STICK, _SLIP = GUARDS.slice("stick"), GUARDS.slice("slip")


@dataclass(frozen=True)
class BlockRun:
    """t (N,) s; x (N,) m along the slope (uphill positive); v (N,) m/s;
    slip (N,) the block's slip sign; f_t (N,) N the ground's force along
    the slope; f_n (N,) N its normal force; events: (t, 'slip' | 'stick')."""

    t: np.ndarray
    x: np.ndarray
    v: np.ndarray
    slip: np.ndarray
    f_t: np.ndarray
    f_n: np.ndarray
    events: list = field(default_factory=list)


@dataclass(frozen=True)
class Block:
    """slope: rad (positive uphill along +x); mu: Coulomb coefficient;
    mass: kg; length, height: m (the block's bottom and its height; its
    centre of mass at the middle); g: m/s^2."""

    slope: float
    mu: float
    mass: float = 10.0
    length: float = 0.3
    height: float = 0.1
    g: float = 9.81

    def _functions(self):
        q, qd = ca.SX.sym("q", 9), ca.SX.sym("qd", 9)
        slip = ca.SX.sym("slip", 2)
        act = ca.DM([1, 1, 0, 0, 0, 0])
        a = self.slope
        n, t = ca.DM([-math.sin(a), math.cos(a)]), ca.DM([math.cos(a), math.sin(a)])
        rows_n, rows_t, adq_n, adq_t = [], [], [], []
        for dx in (self.length / 2, -self.length / 2):  # toe (front), heel
            r = ca.DM([dx, -self.height / 2])
            th = q[2]
            Rm = ca.vertcat(ca.horzcat(ca.cos(th), -ca.sin(th)), ca.horzcat(ca.sin(th), ca.cos(th)))
            dR = ca.vertcat(ca.horzcat(-ca.sin(th), -ca.cos(th)), ca.horzcat(ca.cos(th), -ca.sin(th)))
            J = ca.horzcat(ca.DM.eye(2), dR @ r, ca.DM.zeros(2, 6))
            acc = -Rm @ r * qd[2] ** 2  # d/dt (J) qd
            rows_n.append(n.T @ J)
            rows_t.append(t.T @ J)
            adq_n.append(n.T @ acc)
            adq_t.append(t.T @ acc)
        A = ca.vertcat(rows_n[0], rows_n[1], ca.DM.zeros(2, 9), rows_t[0], rows_t[1], ca.DM.zeros(4, 9))
        Adq = ca.vertcat(adq_n[0], adq_n[1], 0, 0, adq_t[0], adq_t[1], 0, 0, 0, 0)
        inertia = self.mass * (self.length ** 2 + self.height ** 2) / 12
        M = ca.diag(ca.vertcat(self.mass, self.mass, inertia, ca.DM.ones(6)))
        hG = ca.vertcat(0, self.mass * self.g, ca.DM.zeros(7))
        f = row_flags(ca.vertcat(act))
        b = -Adq - 20.0 * (A @ qd)  # a Baumgarte velocity term, as the flow's (no position term: a line)
        qdd, lam, _ = friction_acceleration_function()(M, hG, A, b, f, ca.DM.zeros(9), self.mu, slip)
        stick, slipg, aux_f = friction_terms(A=A, Adq=Adq, qd=qd, qdd=qdd, lam=lam, act=act, mu=self.mu, slip=slip)
        return ca.Function("block", [q, qd, slip], [qdd, lam, stick, slipg, aux_f])

    def impact_model(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q (9,), M (9, 9), A (10, 9) in ROWS order) of the block lying on the
        slope, both corners on it (toe_r, heel_r): the terms of an impact of
        eq. (5) (`walktune.contact.impact`, `walktune.contact.impact_friction`:
        their `model`), in numpy. Its rows: each corner's velocity along the
        slope's normal and along its tangent (1, tan a) / |.|."""
        a = self.slope
        q = np.zeros(9)
        q[2] = a
        q[0], q[1] = -math.sin(a) * self.height / 2, math.cos(a) * self.height / 2
        n, t = np.array([-math.sin(a), math.cos(a)]), np.array([math.cos(a), math.sin(a)])
        dR = np.array([[-math.sin(a), -math.cos(a)], [math.cos(a), -math.sin(a)]])
        A = np.zeros((10, 9))
        for k, dx in enumerate((self.length / 2, -self.length / 2)):  # toe (front), heel
            J = np.hstack((np.eye(2), (dR @ np.array([dx, -self.height / 2]))[:, None], np.zeros((2, 6))))
            A[k], A[4 + k] = n @ J, t @ J
        inertia = self.mass * (self.length ** 2 + self.height ** 2) / 12
        M = np.diag(np.r_[self.mass, self.mass, inertia, np.ones(6)])
        return q, M, A

    def run(self, *, duration: float, v0: float = 0.0, dt: float = 1e-3) -> BlockRun:
        """RK4 steps of dt from rest on the slope (or sliding at v0 m/s along
        it), events located as the simulator locates them."""
        F = self._functions()
        a = self.slope
        q = np.zeros(9)
        q[2] = a  # the block's bottom along the slope, its corners on the line
        q[0], q[1] = -math.sin(a) * self.height / 2, math.cos(a) * self.height / 2
        qd = np.zeros(9)
        qd[0], qd[1] = v0 * math.cos(a), v0 * math.sin(a)

        def evaluate(x, mode):
            qdd, lam, stick, slipg, fa = (np.asarray(v, float).ravel() for v in F(x[:9], x[9:], mode.slip_signs()))
            g = np.full(_NG, 1e6)
            g[_STICK], g[_SLIP] = stick, slipg
            aux = np.zeros(AUX.size)
            aux[AUX.slice("lam")] = lam
            aux[AUX.slice("slip").start:AUX.slice("a_t").stop] = fa  # slip, f_t, v_t, a_t
            return g, aux, qdd

        def select(x):
            base = Mode(0b11)
            _, aux0, _ = evaluate(x, base)
            best, best_v = base, math.inf
            for m in slip_options(base, aux0):
                v = friction_violation(m, evaluate(x, m)[1], self.mu, aux0)
                if v == 0.0:
                    return m
                if v < best_v:
                    best, best_v = m, v
            return best

        def rk4(x, h, mode):
            def fx(z):
                return np.r_[z[9:], evaluate(z, mode)[2]]
            k1 = fx(x)
            k2 = fx(x + h / 2 * k1)
            k3 = fx(x + h / 2 * k2)
            k4 = fx(x + h * k3)
            return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

        x = np.r_[q, qd]
        mode = select(x)
        thr = G.thresholds(mode.act)
        t = 0.0
        T, X, V, S, FT, FN, events = [], [], [], [], [], [], []
        tdir = np.array([math.cos(a), math.sin(a)])
        while t < duration - 1e-12:
            g, aux, _ = evaluate(x, mode)
            T.append(t)
            X.append(float(x[0:2] @ tdir))
            V.append(float(x[9:11] @ tdir))
            S.append(mode.slip[0])
            FT.append(float(aux[AUX.slice("f_t")][0]))
            FN.append(float(aux[AUX.slice("lam")][0] + aux[AUX.slice("lam")][1]))
            h = min(dt, duration - t)
            xn = rk4(x, h, mode)
            gn = evaluate(xn, mode)[0]
            viol = G.violated(gn, thr)
            if viol:
                def advance(tau, x0=x, m=mode):
                    return rk4(x0, tau, m)
                def guards_at(z, m=mode):
                    return evaluate(z, m)[0]
                tau, xe, _ = G.locate(advance, guards_at, x, h, viol, thr, mode.act)
                t += tau
                x = xe
                new = select(x)
                kind = "slip" if new.slip[0] else "stick"
                if new != mode:
                    events.append((t, kind))
                mode = new
                continue
            x, t = xn, t + h
        return BlockRun(t=np.array(T), x=np.array(X), v=np.array(V), slip=np.array(S), f_t=np.array(FT),
                        f_n=np.array(FN), events=events)
