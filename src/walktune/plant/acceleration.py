"""Eq. (7) with the mode's rows of eq. (3) masked, and the model's terms.

`model_function` gives the model's terms at a state (M, h + G, A, Adot qd,
gaps, tangential positions, the fall heights); `acceleration_function`
gives eq. (7), qdd = a + M^-1 A^T (A M^-1 A^T)^-1 (b - A a) with
a = M^-1 (Q - h - G), for the rows a 0/1 flag vector selects (`row_flags`),
with the multipliers lambda and d lambda / d Q. All Cholesky-based
(`walktune.plant.symlinalg`); pure CasADi SX.

Rows of eq. (3) in a mode (ROWS order): the normal row of each active point,
the no-slip row of each active point except the heel of a foot whose toe is
also active (the two rows are then identical: one of them is kept, so the
active rows stay independent), the stop row of each active knee.
"""
from __future__ import annotations

from typing import Any

import casadi as ca

from walktune.model.symbolic import build_expressions
from walktune.plant.layout import FORCE_ROWS
from walktune.plant.symlinalg import chol_upper, solve_R, solve_RT, spd_solve
from walktune.plant.terrain import N_TP, contact_geometry

__all__ = ["acceleration_function", "constraint_force", "ground_model_function", "model_function", "row_flags"]


def row_flags(act: Any) -> Any:
    """Flags (10,) of the rows of eq. (3) that a mode uses (ROWS order)."""
    return ca.vertcat(
        act[0], act[1], act[2], act[3],
        act[0], act[1] * (1 - act[0]), act[2], act[3] * (1 - act[2]),
        act[4], act[5],
    )


def constraint_force(lam: Any) -> Any:
    """Rows of the six constraints' forces (normal rows and knee rows) of a
    (10,) multiplier vector or a (10, k) matrix."""
    return lam[list(FORCE_ROWS), :]


def model_function(params: Any) -> ca.Function:
    """wt_model(q, qd, slope) -> M, hG (h + G), A, Adq (Adot qd), gaps (6,),
    s (4,: the contact points along the ground), fall (5,: the torso CoM and
    both knees above the ground, both ankles ahead of the hip) of the biped
    `params` (`walktune.model.symbolic`): one SX function, called once per stage."""
    e = build_expressions(params)
    q, qd, slope = e.q, e.qd, e.slope
    n = ca.vertcat(-ca.sin(slope), ca.cos(slope))
    t = ca.vertcat(ca.cos(slope), ca.sin(slope))
    fall = ca.vertcat(ca.dot(n, e.points["com"]), ca.dot(n, e.points["knee_r"]), ca.dot(n, e.points["knee_l"]),
                      ca.dot(t, e.points["ankle_r"] - e.points["hip"]),
                      ca.dot(t, e.points["ankle_l"] - e.points["hip"]))
    return ca.Function(
        "wt_model", [q, qd, slope],
        [e.M, e.bias, e.A, e.Adot_qd, e.gaps, e.tangential, fall],
        ["q", "qd", "slope"], ["M", "hG", "A", "Adq", "gaps", "s", "fall"],
    )


def ground_model_function(params: Any) -> ca.Function:
    """wt_model_ground(q, qd, slope, tp) -> M, hG, A, Adq, gaps, s, r (4,), fall:
    `model_function`'s terms on a ground with the height profile tp
    (`walktune.plant.terrain.contact_geometry`: the rows of eq. (3), the
    gaps and the fall heights follow it); r = 1 / sqrt(1 + d'^2) at the four
    points (the no-slip drift's scale)."""
    e = build_expressions(params)
    q, qd, slope = e.q, e.qd, e.slope
    t = ca.vertcat(ca.cos(slope), ca.sin(slope))
    tp = ca.SX.sym("tp", N_TP)
    A, Adq, gaps, s, r, fall = contact_geometry(e, slope, tp)
    fall = ca.vertcat(fall, ca.dot(t, e.points["ankle_r"] - e.points["hip"]),
                      ca.dot(t, e.points["ankle_l"] - e.points["hip"]))
    return ca.Function(
        "wt_model_ground", [q, qd, slope, tp],
        [e.M, e.bias, A, Adq, gaps, s, r, fall],
        ["q", "qd", "slope", "tp"], ["M", "hG", "A", "Adq", "gaps", "s", "r", "fall"],
    )


def acceleration_function() -> ca.Function:
    """wt_plant(M, hG, A, b, f, Q) -> qdd, lam, dlam_dQ: eq. (7) with the
    rows whose flag f (10,) is 0 masked out (their multipliers 0)."""
    M = ca.SX.sym("M", 9, 9)
    hG = ca.SX.sym("hG", 9)
    A = ca.SX.sym("A", 10, 9)
    b = ca.SX.sym("b", 10)
    f = ca.SX.sym("f", 10)
    Q = ca.SX.sym("Q", 9)
    R = chol_upper(M)
    a = solve_R(R, solve_RT(R, Q - hG))            # a = M^-1 (Q - h - G)
    Ct = solve_RT(R, (A * ca.repmat(f, 1, 9)).T)   # C^T = R^-T A^T (masked rows)
    G = Ct.T @ Ct + ca.diag(1 - f)
    lam = spd_solve(G, f * (b - A @ a))            # (C C^T)^-1 (b - A a)
    qdd = a + solve_R(R, Ct @ lam)                 # eq. (7): a + R^-1 C^+ (b - A a)
    # d lambda / d Q = -(C C^T)^-1 C R^-T (masked): lambda is affine in Q
    dlam = -spd_solve(G, Ct.T @ solve_RT(R, ca.SX.eye(9)))
    return ca.Function("wt_plant", [M, hG, A, b, f, Q], [qdd, lam, dlam],
                       ["M", "hG", "A", "b", "f", "Q"], ["qdd", "lam", "dlam_dQ"])
