"""The desired generalized forces Q_d of eqs. (16)-(17).

Seven spring-damper elements: the torso (inertial frame), both thighs
(inertial frame), both knees and ankles (relative angles). With the feedback
vector phi (7,) = [th, th1, th2-th1, th3-th2+pi/2, th4, th5-th4, th6-th5+pi/2]
and attraction points phi_d = [th_b, th_l^r, 0, th_a^r, th_l^l, 0, th_a^l],
each element's torque is tau_i = -k_i (phi_i - phi_d,i) - b_i phidot_i and
Q_d = S^T tau with S = d phi / d q, which is exactly eq. (16)
Q_d = -K_d (phi - phi_d) - B_d phidot with K_d of eq. (17) (knee entry of the
th2 row read as k_d3^r, model.md). Works on casadi SX/MX and on numpy.

Gain vector g (19,) (see `walktune.controller.gains.Gains.vector`):
[k_d1, b_d1, th_b, then per leg right, left: k_d2, k_d3, k_d4, b_d2, b_d3,
b_d4, th_l, th_a]; N m/rad, N m s/rad, rad.
"""
from __future__ import annotations

import math

import numpy as np

#: S = d phi / d q (7, 9).
S = np.zeros((7, 9))
S[0, 2] = 1
S[1, 3] = 1
S[2, 4], S[2, 3] = 1, -1
S[3, 5], S[3, 4] = 1, -1
S[4, 6] = 1
S[5, 7], S[5, 6] = 1, -1
S[6, 8], S[6, 7] = 1, -1
PHI_OFFSET = np.array([0, 0, 0, math.pi / 2, 0, 0, math.pi / 2])


def elements(q, qd, g, lib=np):
    """Element torques tau (7,), N m, and rates phidot (7,), rad/s, of eq. (16).

    q, qd: (9,); g: (19,) gain vector; lib: numpy or casadi (for symbols).
    """
    phi = [q[2], q[3], q[4] - q[3], q[5] - q[4] + math.pi / 2, q[6], q[7] - q[6], q[8] - q[7] + math.pi / 2]
    phid = [qd[2], qd[3], qd[4] - qd[3], qd[5] - qd[4], qd[6], qd[7] - qd[6], qd[8] - qd[7]]
    k1, b1, thb = g[0], g[1], g[2]
    r, l = g[3:11], g[11:19]
    K = [k1, r[0], r[1], r[2], l[0], l[1], l[2]]
    B = [b1, r[3], r[4], r[5], l[3], l[4], l[5]]
    ref = [thb, r[6], 0, r[7], l[6], 0, l[7]]
    tau = [-K[i] * (phi[i] - ref[i]) - B[i] * phid[i] for i in range(7)]
    if lib is np:
        return np.array(tau, float), np.array(phid, float)
    return lib.vertcat(*tau), lib.vertcat(*phid)


def desired_forces(q, qd, g, lib=np):
    """Q_d (9,) of eq. (16): S^T tau; N on x, y (always 0), N m on the angles."""
    tau, _ = elements(q, qd, g, lib)
    if lib is np:
        return S.T @ tau
    return lib.DM(S.T) @ tau
