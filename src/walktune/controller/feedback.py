"""The desired generalized forces Q_d of eqs. (16)-(17).

Seven spring-damper elements: the torso (inertial frame), both thighs
(inertial frame), both knees and ankles (relative angles). With the feedback
vector phi (7,) = [th, th1, th2-th1, th3-th2+pi/2, th4, th5-th4, th6-th5+pi/2]
and attraction points phi_d = [th_b, th_l^r, 0, th_a^r, th_l^l, 0, th_a^l],
each element's torque is tau_i = -k_i (phi_i - phi_d,i) - b_i phidot_i and
Q_d = S^T tau with S = d phi / d q, which is exactly eq. (16)
Q_d = -K_d (phi - phi_d) - B_d phidot with K_d of eq. (17) (knee entry of the
th2 row read as k_d3^r, model.md). Works on casadi SX/MX and on numpy.

Gain vector g (19,) in the layout of `walktune.controller.gain_layout`
(`Gains.vector`): [k_d1, b_d1, th_b, then per leg right, left: k_d2, k_d3,
k_d4, b_d2, b_d3, b_d4, th_l, th_a]; N m/rad, N m s/rad, rad.
"""
from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np

from walktune.controller.gain_layout import (
    B_ANKLE, B_HIP, B_KNEE, B_TORSO, K_ANKLE, K_HIP, K_KNEE, K_TORSO, TH_A, TH_B, TH_L, vector_index,
)

__all__ = ["S", "PHI_OFFSET", "elements", "desired_forces"]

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


#: A numpy array or a casadi SX/MX: the law is written once for both (`lib`).
Vector = Any


def elements(q: Vector, qd: Vector, g: Vector, lib: ModuleType = np) -> tuple[Vector, Vector]:
    """Element torques tau (7,), N m, and rates phidot (7,), rad/s, of eq. (16).

    q, qd: (9,); g: (19,) gain vector; lib: numpy or casadi (for symbols).
    """
    phi = [q[2], q[3], q[4] - q[3], q[5] - q[4] + math.pi / 2, q[6], q[7] - q[6], q[8] - q[7] + math.pi / 2]
    phid = [qd[2], qd[3], qd[4] - qd[3], qd[5] - qd[4], qd[6], qd[7] - qd[6], qd[8] - qd[7]]
    def leg(column: int) -> tuple[Vector, Vector]:  # the column of the right and of the left leg
        return g[vector_index(0, column)], g[vector_index(1, column)]

    (k2r, k2l), (k3r, k3l), (k4r, k4l) = leg(K_HIP), leg(K_KNEE), leg(K_ANKLE)
    (b2r, b2l), (b3r, b3l), (b4r, b4l) = leg(B_HIP), leg(B_KNEE), leg(B_ANKLE)
    (thl_r, thl_l), (tha_r, tha_l) = leg(TH_L), leg(TH_A)
    # phi order: torso, right thigh, knee, ankle, left thigh, knee, ankle
    K = [g[K_TORSO], k2r, k3r, k4r, k2l, k3l, k4l]
    B = [g[B_TORSO], b2r, b3r, b4r, b2l, b3l, b4l]
    ref = [g[TH_B], thl_r, 0, tha_r, thl_l, 0, tha_l]
    tau = [-K[i] * (phi[i] - ref[i]) - B[i] * phid[i] for i in range(7)]
    if lib is np:
        return np.array(tau, float), np.array(phid, float)
    return lib.vertcat(*tau), lib.vertcat(*phid)


def desired_forces(q: Vector, qd: Vector, g: Vector, lib: ModuleType = np) -> Vector:
    """Q_d (9,) of eq. (16): S^T tau; N on x, y (always 0), N m on the angles."""
    tau, _ = elements(q, qd, g, lib)
    if lib is np:
        return S.T @ tau
    return lib.DM(S.T) @ tau
