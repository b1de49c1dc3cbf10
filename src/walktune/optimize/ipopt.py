"""IPOPT on the optimiser's stride NLP: its settings, the iteration callback, and the result.

`solve(nlp)` builds CasADi's `nlpsol` over a `walktune.optimize.nlp.StrideNLP`
(its variables w, objective f, constraints g and their bounds) and returns
an `NLPSolution` (`StrideNLP.solution` at IPOPT's point, with IPOPT's
status and timing).
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from walktune import interrupt

__all__ = ["HESSIAN", "IterationCallback", "LM_HISTORY", "MU_INIT", "MU_STRATEGY", "PUSH", "SCALING", "NLPSolution", "solve"]

log = logging.getLogger(__name__)

#: IPOPT's settings: the objective x 1000 and a small, monotone barrier
#: parameter, so that the barrier keeps the power slacks within ~mu / (d f /
#: d s) of the power (a fraction of a watt); the start point (the simulated
#: gait) is nearly feasible, so the iterates start close to the bounds
_OBJ_SCALE = 1000.0
MU_INIT = 1e-4
MU_STRATEGY = "monotone"
SCALING = "none"
HESSIAN = "limited-memory"
LM_INIT, LM_VAL = "scalar1", 1.0
LM_HISTORY = 20
PUSH = 1e-4


@dataclass
class NLPSolution:
    """IPOPT's result, unscaled. status: IPOPT's return status; success;
    gains (n,) in flat units; durations (phases,) s; X: list of (18, n_k+1)
    node states; objective: the NLP's cot (or other objective); period, s;
    stride_length, m; iterations."""

    status: str
    success: bool
    gains: np.ndarray
    durations: np.ndarray
    X: list
    objective: float
    period: float
    stride_length: float
    iterations: int
    w: np.ndarray
    lam_g: np.ndarray | None = None
    max_violation: float = math.nan
    #: per callback of IPOPT (CasADi's stats: nlp_f, nlp_g, nlp_grad_f,
    #: nlp_jac_g) and the whole solve ('total', this process's CPU time):
    #: (wall s, CPU s, evaluations)
    timing: dict = field(default_factory=dict)


def solve(nlp: Any, *, max_iter: int = 50, tol: float = 1e-6, callback: Any = None, print_level: int = 0,
          max_time: float | None = None) -> NLPSolution:
    """Run IPOPT (limited-memory Hessian). callback(iteration, objective,
    violation, w) is called once per IPOPT iteration."""
    opts: dict[str, Any] = {"ipopt.max_iter": int(max_iter), "ipopt.tol": tol, "ipopt.acceptable_tol": 10 * tol,
            "ipopt.constr_viol_tol": 1e-6, "ipopt.hessian_approximation": HESSIAN,
            "ipopt.print_level": print_level, "print_time": print_level > 0, "ipopt.sb": "yes",
            "ipopt.mu_strategy": MU_STRATEGY, "ipopt.mu_init": MU_INIT,
            "ipopt.bound_push": PUSH, "ipopt.bound_frac": PUSH, "ipopt.slack_bound_push": PUSH,
            "ipopt.slack_bound_frac": PUSH, "ipopt.bound_mult_init_method": "mu-based",
            "ipopt.nlp_scaling_method": SCALING,
            "ipopt.limited_memory_initialization": LM_INIT, "ipopt.limited_memory_init_val": LM_VAL,
            "ipopt.limited_memory_max_history": LM_HISTORY}
    if max_time is not None:
        opts["ipopt.max_wall_time"] = float(max_time)
    it_cb = None
    if callback is not None:
        it_cb = _IterationCallback(nlp, callback)
        opts["iteration_callback"] = it_cb
    # the objective x 100 (cot ~ 0.1): a barrier on the power slacks then
    # keeps them near their bounds (s ~ mu / d f / d s)
    # building the problem (its derivatives over the whole stride) is one C++ call of 15-30 s that
    # never returns to Python: a signal in it ends the process (`interrupt.native_section`)
    log.info("building IPOPT's problem (%d variables, %d constraints)", nlp.w.shape[0], nlp.g.shape[0])
    with interrupt.native_section():
        solver = ca.nlpsol("wt_optimize", "ipopt", {"x": nlp.w, "f": _OBJ_SCALE * nlp.f, "g": nlp.g}, opts)
    interrupt.check()
    wall0, cpu0 = time.perf_counter(), time.process_time()
    with interrupt.native_section():
        sol = solver(x0=nlp.w0, lbx=nlp.lbw, ubx=nlp.ubw, lbg=nlp.lbg, ubg=nlp.ubg)
    interrupt.check()  # a signal that CasADi's own check turned into IPOPT's stop
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    stats = solver.stats()
    wv = np.array(sol["x"]).ravel()
    out = nlp.solution(wv, status=stats["return_status"], success=bool(stats["success"]),
                        iterations=int(stats.get("iter_count", -1)), lam_g=np.array(sol["lam_g"]).ravel())
    names = [k[len("t_wall_"):] for k in stats if k.startswith("t_wall_")]
    out.timing = {n: (float(stats["t_wall_" + n]), float(stats.get("t_proc_" + n, math.nan)),
                      int(stats.get("n_call_" + n, 0))) for n in names}
    out.timing["total"] = (wall, cpu, 1)
    return out


class IterationCallback(ca.Callback):
    """IPOPT's iteration callback (CasADi's nlpsol `iteration_callback`) over nx variables and ng constraints:
    each iteration calls `iteration(it, x, f, g)` with IPOPT's point x (nx,), its objective f divided by
    obj_scale (the scale the NLP's objective was given) and its constraints g (ng,); a True return stops IPOPT.
    Subclasses define `iteration`."""

    def __init__(self, name: str, *, nx: int, ng: int, obj_scale: float = 1.0) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.obj_scale, self.it = nx, ng, obj_scale, 0
        self.construct(name, {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        if n == "f":
            return ca.Sparsity.scalar()
        if n in ("x", "lam_x"):
            return ca.Sparsity.dense(self.nx)
        if n in ("g", "lam_g"):
            return ca.Sparsity.dense(self.ng)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        stop = self.iteration(self.it, np.array(arg[0]).ravel(), float(arg[1]) / self.obj_scale,
                              np.array(arg[2]).ravel())
        self.it += 1
        return [1 if stop else 0]  # nonzero: IPOPT stops

    def iteration(self, it: int, x: np.ndarray, f: float, g: np.ndarray) -> bool:
        """One IPOPT iteration's point; True stops IPOPT."""
        raise NotImplementedError


class _IterationCallback(IterationCallback):
    """The stride NLP's: calls report(iteration, objective, constraint violation, w)."""

    def __init__(self, nlp: Any, report: Any) -> None:
        self.nlp, self.report = nlp, report
        super().__init__("wt_opt_iteration", nx=nlp.w.shape[0], ng=nlp.g.shape[0], obj_scale=_OBJ_SCALE)

    def iteration(self, it, x, f, g):
        self.report(it, f, self.nlp.violation(g), x)
        return False
