"""The monodromy matrix of the optimiser's discretised stride, and its largest Floquet multiplier.

At a point of a `walktune.optimize.nlp.StrideNLP`, with the gains held: d
x_post / d x0 by the implicit function theorem on the NLP's equality
constraints (continuity, resets, the ending guards = 0), so the event times
move with the state and the saltation of each event is included.
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from walktune import interrupt

__all__ = ["floquet_max", "monodromy"]


def monodromy(nlp: Any, wv: np.ndarray) -> np.ndarray:
    """The monodromy matrix (18, 18) of the discretised stride at the
    point wv, gains held: d x_post / d x0, with x0 the state after the
    first impact and x_post the state after the stride's last impact.
    By the implicit function theorem on the equality constraints
    (continuity, resets, the ending guards = 0), so the event times move
    with the state: the saltation of each event is included."""
    with interrupt.native_section():  # the Jacobian of the whole NLP: one long C++ call
        if not hasattr(nlp, "_jac_fn"):
            nlp._jac_fn = ca.Function("wt_opt_jac", [nlp.w], [ca.jacobian(nlp.g, nlp.w),
                                                               ca.jacobian(nlp.xpost_expr, nlp.w)])
        Jg, Jx = (ca.DM(v).sparse() for v in nlp._jac_fn(wv))
    Jg, Jx = sp.csc_matrix(Jg), sp.csc_matrix(Jx)
    drop = np.zeros(len(nlp.lbg), bool)
    for tag, start, n in nlp._tags:
        if tag in ("periodic", "speed"):
            drop[start:start + n] = True
    eq = np.where((nlp.lbg == nlp.ubg) & ~drop)[0]
    s0 = nlp._index["X0"][0]
    cols_x0 = np.arange(s0, s0 + 18)
    columns: list[int] = []
    for k in range(len(nlp.phases)):
        for name in (f"X{k}", f"tau{k}"):
            st, size, _ = nlp._index[name]
            columns.extend(range(st + 18 if name == "X0" else st, st + size))
    unknown = np.array(columns)
    A = Jg[eq][:, unknown].tocsc()
    B = Jg[eq][:, cols_x0].toarray()
    if A.shape[0] != A.shape[1]:
        raise RuntimeError(f"monodromy: {A.shape[0]} equations for {A.shape[1]} unknowns")
    dr = -spla.spsolve(A, B)
    return Jx[:, cols_x0].toarray() + Jx[:, unknown].toarray() @ dr


def floquet_max(nlp: Any, wv: np.ndarray) -> float:
    """Largest |Floquet multiplier|: eigenvalues of the monodromy without
    the x row and column (the translation along the ground is neutral)."""
    Phi = monodromy(nlp, wv)
    return float(np.max(np.abs(np.linalg.eigvals(Phi[1:, 1:]))))
