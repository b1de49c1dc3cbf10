"""IPOPT on the limit-cycle node (`walktune.optimize.cycle.CycleProblem`): `solve_cycle`.

CasADi's IPOPT (limited-memory Hessian) sees the node through two
`casadi.Callback`s: the values (f = cot_positive; g = the closure (dim), the
speed, rho; rho only with `solve_cycle(stability=True)`) and their exact
Jacobian (`CycleProblem.evaluate`'s rows and `CycleProblem.rho_jacobian`).
A rejected stride (its events changed, it
fell, or missed the section) returns NaN: IPOPT then cuts its step back
(its line search treats a failed evaluation so), and the rejection is
counted in `CycleSolution.rejected`.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from walktune import interrupt
from walktune.optimize.cycle import CycleProblem
from walktune.optimize.ipopt import IterationCallback

__all__ = ["OBJ_SCALE", "CycleSolution", "solve_cycle"]

#: the objective x 100 (cot ~ 0.1-0.2) against constraints of order 1e-3 - 1
OBJ_SCALE = 100.0
#: the initial scalar of IPOPT's limited-memory Hessian (B0 = LM_INIT_VAL I): the first step is -grad f / this;
#: the scaled cot's gradient is ~10 per unit of a scaled gain (100 % of its value), and the stride keeps its
#: events over a few percent of a gain
LM_INIT_VAL = 200.0
#: IPOPT's line search cuts a step by this factor after a rejected stride (its default 0.5): a step that leaves
#: the start's events is usually far beyond the switch, and each cut costs a traced stride
ALPHA_RED = 0.25


@dataclass
class CycleSolution:
    """IPOPT's result. status, success, iterations; x (n + nz,): its point; iterates: (iteration, cot,
    violation, x) per IPOPT iteration; rejected: the reasons of rejected strides; evaluations: traced strides
    (values), jacobians: Jacobian evaluations; seconds: wall time of the solve; rho_max: the largest rho of the
    strides IPOPT evaluated (-inf: none)."""

    status: str
    success: bool
    iterations: int
    x: np.ndarray
    iterates: list = field(default_factory=list)
    rejected: list = field(default_factory=list)
    evaluations: int = 0
    jacobians: int = 0
    seconds: float = math.nan
    rho_max: float = -math.inf


class _Values(ca.Callback):
    """x (n + nz) -> (f, g...) of the nodes (NaN for a rejected stride)."""

    def __init__(self, owner: _Node) -> None:
        ca.Callback.__init__(self)
        self.owner = owner
        self.construct("wt_cycle_values", {"enable_fd": False})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.owner.nx)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1 + self.owner.ng)

    def eval(self, arg):
        return [ca.DM(self.owner.values(np.array(arg[0]).ravel()))]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        self.owner.jac_cb = _Jacobian(self.owner, name, opts)
        return self.owner.jac_cb


class _Jacobian(ca.Callback):
    """(x, the values) -> d (f, g) / dx, dense."""

    def __init__(self, owner: _Node, name: str, opts: dict) -> None:
        ca.Callback.__init__(self)
        self.owner = owner
        self.construct(name, opts)

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.owner.nx) if i == 0 else ca.Sparsity.dense(1 + self.owner.ng)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(1 + self.owner.ng, self.owner.nx)

    def eval(self, arg):
        return [ca.DM(self.owner.jacobian(np.array(arg[0]).ravel()))]


class _Node:
    """The callbacks' shared state: the problem, the constraint layout (stability: with the rho row), counters;
    rho_max: the largest rho of the strides evaluated."""

    def __init__(self, prob: CycleProblem, *, speed: float, speed_tol: float, bound: float,
                 stability: bool = True) -> None:
        self.prob, self.speed, self.speed_tol, self.bound = prob, speed, speed_tol, bound
        self.stability = stability
        self.nx, self.ng = prob.n + prob.nz, prob.nz + 1 + int(stability)
        self.jacobians = 0
        self.rho_max = -math.inf
        self.jac_cb: _Jacobian | None = None
        self.error: BaseException | None = None

    def values(self, x: np.ndarray) -> np.ndarray:
        nan = np.full(1 + self.ng, np.nan)
        if self.error is not None:
            return nan
        try:
            pt = self.prob.evaluate(x)
        except BaseException as exc:  # a bug or an interrupt: raised by solve_cycle once IPOPT has stopped
            self.error = exc
            return nan
        if not pt.ok:
            return nan
        self.rho_max = max(self.rho_max, pt.rho)
        return np.r_[OBJ_SCALE * pt.cot, pt.closure, pt.speed - self.speed, [pt.rho] if self.stability else []]

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        self.jacobians += 1
        nan = np.full((1 + self.ng, self.nx), np.nan)
        if self.error is not None:
            return nan
        try:
            pt = self.prob.evaluate(x)
            if not pt.ok or pt.jacobian is None:
                return nan
            drho = self.prob.rho_jacobian(x) if self.stability else np.zeros((0, self.nx))
        except ArithmeticError as exc:  # a shifted stride changed its events: this point is rejected
            self.prob.rejected.append(str(exc))
            return nan
        except BaseException as exc:  # a bug or an interrupt: raised by solve_cycle once IPOPT has stopped
            self.error = exc
            return nan
        return np.vstack([OBJ_SCALE * pt.jacobian[0], pt.jacobian[1:], drho])

    def violation(self, x: np.ndarray) -> float:
        """max(|closure|, the speed's excess over its band, rho's over the bound) at x (inf: rejected)."""
        pt = self.prob.evaluate(x)
        if not pt.ok:
            return math.inf
        return float(max(np.abs(pt.closure).max(), abs(pt.speed - self.speed) - self.speed_tol,
                         pt.rho - self.bound, 0.0))

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        dim = self.prob.nz
        lbg = np.r_[np.zeros(dim), -self.speed_tol, [-np.inf] if self.stability else []]
        ubg = np.r_[np.zeros(dim), self.speed_tol, [self.bound] if self.stability else []]
        return lbg, ubg


class _Iterations(IterationCallback):
    """IPOPT's iteration callback: records (iteration, cot, violation, x) and reports (iteration, cot,
    violation); stops IPOPT once a callback raised."""

    def __init__(self, node: _Node, report: Any) -> None:
        self.node, self.report = node, report
        self.rows: list[tuple] = []
        super().__init__("wt_cycle_iteration", nx=node.nx, ng=node.ng, obj_scale=OBJ_SCALE)

    def iteration(self, it, x, f, g):
        if self.node.error is not None:
            return True
        viol = self.node.violation(x)
        self.rows.append((it, f, viol, x))
        if self.report is not None:
            self.report(it, f, viol)
        return self.node.error is not None


def solve_cycle(prob: CycleProblem, x0: np.ndarray, *, speed: float, speed_tol: float, bound: float,
                max_iter: int = 30, tol: float = 1e-6, progress: Any = None,
                max_time: float | None = None, box: tuple[np.ndarray, np.ndarray] | None = None,
                stability: bool = True) -> CycleSolution:
    """IPOPT from x0 (n + nz,) on min cot s.t. closure = 0, |v - speed| <= speed_tol, rho <= bound, the gains in
    the selection's bounds. progress(iteration, cot, violation) per IPOPT iteration; max_time: IPOPT's wall time
    (s); box: (low, high) of u (n,) within the selection's bounds (a trust region), default those bounds.
    stability False: without the constraint rho <= bound (nor d rho's four stride Jacobians per Jacobian; the
    violation still counts rho's excess): for a bound far from active, which `CycleSolution.rho_max` tells."""
    node = _Node(prob, speed=speed, speed_tol=speed_tol, bound=bound, stability=stability)
    lo, hi = prob.sel.z_bounds() if box is None else box
    lbx = np.r_[lo, np.full(prob.nz, -np.inf)]
    ubx = np.r_[hi, np.full(prob.nz, np.inf)]
    X = ca.MX.sym("x", node.nx)
    values = _Values(node)
    fg = values(X)
    iters = _Iterations(node, progress)
    opts: dict[str, Any] = {
        "ipopt.max_iter": int(max_iter), "ipopt.tol": tol, "ipopt.acceptable_tol": 10 * tol,
        "ipopt.constr_viol_tol": 1e-7, "ipopt.hessian_approximation": "limited-memory",
        "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
        "ipopt.mu_strategy": "adaptive", "ipopt.bound_push": 1e-6, "ipopt.bound_frac": 1e-6,
        "ipopt.nlp_scaling_method": "none", "iteration_callback": iters,
        "ipopt.limited_memory_initialization": "scalar1", "ipopt.limited_memory_init_val": LM_INIT_VAL,
        "show_eval_warnings": False, "ipopt.max_soc": 0, "ipopt.alpha_red_factor": ALPHA_RED,
    }
    if max_time is not None:
        opts["ipopt.max_wall_time"] = float(max_time)
    solver = ca.nlpsol("wt_cycle", "ipopt", {"x": X, "f": fg[0], "g": fg[1:]}, opts)
    lbg, ubg = node.bounds()
    t0 = time.perf_counter()
    with interrupt.native_section():
        sol = solver(x0=np.asarray(x0, float), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    interrupt.check()
    if node.error is not None:
        raise node.error
    seconds = time.perf_counter() - t0
    stats = solver.stats()
    return CycleSolution(str(stats["return_status"]), bool(stats["success"]), int(stats.get("iter_count", -1)),
                         np.array(sol["x"]).ravel(), iters.rows, list(prob.rejected), prob.evaluations,
                         node.jacobians, seconds, node.rho_max)
