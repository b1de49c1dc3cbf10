"""The multiple-shooting NLP over one stride (CasADi, IPOPT, exact AD).

Variables: the state at every RK4 node of every phase (18 each), each
phase's duration (scaled by its start value), the selected gains (scaled,
`selection.GainSelection`), and one slack per joint and node for the
positive power. Constraints:
- continuity of one RK4 step of the phase's own flow between nodes (the
  simulator's symbolic flow, `_sim.FlowFactory`: eq. (7) with the mode's
  rows; Q_d of eq. (16) in `ideal`, E u with u of eq. (15) in `joints`, the
  sliding constraints held with zero force by the `qp` torques), compiled
  to C with its Jacobian (`_compiled.CompiledFlows`, one library per
  variant, the mode as numbers) and mapped over the phase's nodes;
- the guard that ends each phase is 0 at its last node; at a touch-down or
  knee-stop arrival the plastic impact of eq. (5), for the phase's fixed
  set of held rows, maps the state to the next phase (impulses >= 0, the
  rows left free separate);
- path constraints at every node: the mode's guards >= 0 (held forces push,
  free points and knees clear of their surfaces, sliding multipliers and
  release forces >= 0, torso and knees above their fall heights, the
  forward-leg conditions of the leg states);
- periodicity: the state after the last impact equals the first, shifted
  by the stride length L along x; L = speed x period;
- objective cot_positive = sum of positive joint work / (M g L), the
  positive part of each joint power u_j omega_j by a slack s >= 0,
  s >= u_j omega_j (trapezoidal rule over the nodes).
"""
from __future__ import annotations

import logging
import math
from enum import StrEnum
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from walktune import interrupt
from walktune.contact.constraints import active_rows
from walktune.contact.impact import impact as impact_numeric
from walktune.optimize._compiled import CompiledFlows
from walktune.optimize._sim import AUX, BIG, NG, NX, FlowFactory, gain_table, plant_variant
from walktune.plant.variant import PlantVariant
from walktune.optimize.budget import Deadline
from walktune.optimize.ipopt import NLPSolution, solve
from walktune.optimize.monodromy import floquet_max, monodromy
from walktune.optimize.selection import GainSelection
from walktune.optimize.sequence import StartGaitError, Stride
from walktune.plant.layout import GUARDS
from walktune.plant.variant import Actuation

log = logging.getLogger(__name__)

__all__ = ["END_GUARD_TOL", "OBJECTIVES", "NLPSolution", "Objective", "StrideNLP"]


class Objective(StrEnum):
    """What the NLP minimizes. cot: cot_positive; cot_absolute: absolute joint
    work; feasibility: nothing (the periodic orbit of fixed gains, no slacks)."""

    COT = "cot"
    COT_ABSOLUTE = "cot_absolute"
    FEASIBILITY = "feasibility"


#: the objectives' values
OBJECTIVES = tuple(o.value for o in Objective)
#: guard scale in the constraints: forces (N) x 1e-2, gaps (m, rad) x 10
_FORCE_SCALE, _GAP_SCALE = 1e-2, 10.0
#: slack unit: 100 W
_POWER_UNIT = 100.0
_LEAD = 1e-3
#: the guards of the held-or-free constraints and the last sliding entry (`walktune.plant.layout.GUARDS`)
_CONTACT, _SLIDE_HI = GUARDS.slice("contact"), GUARDS.slice("slide_hi")
#: the guard that ends a phase must be within this (scaled: forces x 1e-2
#: N, gaps x 10 m) of 0 at the simulator's state at the event (located to
#: 1e-11 s; the guard that fired is within its threshold there, 1e-6 N or
#: 1e-9 m); else no guard of the mode is the event (StartGaitError)
END_GUARD_TOL = 1e-3


@dataclass
class _PhaseData:
    n: int
    variant: PlantVariant
    step: ca.Function     # (x, z, anchors, h) -> x_next
    node: ca.Function     # (x, z, anchors) -> guards (NG,), power (6,)
    full: ca.Function     # (x, z, anchors) -> xdot, guards, aux
    guard_rows: list = field(default_factory=list)
    free_lead: dict = field(default_factory=dict)
    lift: list = field(default_factory=list)
    end_guard: int = -1
    reset: ca.Function | None = None   # (x_pre) -> x_post, impulse (>=0 rows), separation
    n_imp: int = 0
    n_sep: int = 0
    comp: CompiledFlows | None = None   # the variant's compiled flow and node functions
    flags: ca.DM | None = None          # the phase's mode as numbers (`Mode.flags`)


class StrideNLP:
    """The NLP of one stride (module docstring).

    biped; gains: the start `Gains`; selection: `GainSelection`; stride:
    `sequence.Stride` (mode sequence and initial guess); actuation: 'ideal'
    or 'joints'; speed: target average speed, m/s (None: free); speed_tol:
    0 (the speed equals the target) or the half-width of a band, m/s; h: target
    RK4 step, s; objective: an `Objective` (or its value); gains_fixed: hold the gains
    at their start values (for the monodromy and the tests); deadline: the
    command's time budget (`budget.Deadline`), checked by the compile and
    between the guess's phases. SIGINT / SIGTERM stop the construction
    between kernel calls (`walktune.interrupt`).
    """

    def __init__(self, *, biped, gains, selection: GainSelection, stride: Stride, actuation: str,
                 speed: float | None, speed_tol: float = 0.0, h: float = 0.0025,
                 objective: Objective | str = Objective.COT, factory: FlowFactory | None = None,
                 deadline: Deadline | None = None):
        if objective not in OBJECTIVES:
            raise ValueError(f"objective = {objective!r}: expected one of {', '.join(OBJECTIVES)}")
        objective = Objective(objective)
        self.biped, self.gains, self.sel, self.stride = biped, gains, selection, stride
        self.actuation, self.speed, self.h, self.objective = actuation, speed, h, objective
        self.speed_tol = float(speed_tol)
        self.ff = factory or FlowFactory(biped)
        self.Mg = biped.params.M * biped.params.g
        nz = len(selection.names)
        self.nz = nz
        P = selection.projection()
        table0 = gain_table(gains).copy()
        table0[P.sum(axis=1) > 0] = 0.0
        self.table0, self.P, self.scale = table0, P, selection.scale
        self.z0 = selection.to_z(selection.start)
        self.phases: list[_PhaseData] = []
        self.deadline = deadline or Deadline()
        x, z, an = ca.SX.sym("x", NX), ca.SX.sym("z", nz), ca.SX.sym("anchors", 4)
        table = ca.DM(table0) + ca.DM(P) @ (ca.DM(self.scale) * z)
        xm, zm, anm, hm = ca.MX.sym("x", NX), ca.MX.sym("z", nz), ca.MX.sym("anchors", 4), ca.MX.sym("h")
        for k, ph in enumerate(stride.phases):
            variant = plant_variant(ph.mode, actuation)
            n = max(3, math.ceil(ph.duration / h))
            interrupt.check()
            comp = CompiledFlows.for_variant(biped, variant, self.ff, deadline=self.deadline)
            flags = ca.DM(ph.mode.flags())
            step = ca.Function(f"wt_opt_step{k}", [xm, zm, anm, hm], [_rk4(comp.flow, xm, self.table_of(zm), anm,
                                                                           flags, hm)],
                               ["x", "z", "anchors", "h"], ["x_next"])
            node = ca.Function(f"wt_opt_node{k}", [xm, zm, anm], [*comp.node(xm, self.table_of(zm), anm, flags)],
                               ["x", "z", "anchors"], ["guards", "power"])
            full = ca.Function(f"wt_opt_full{k}", [x, z, an], [*self.ff.flow(x, ph.mode, table, an, variant, True)],
                               ["x", "z", "anchors"], ["xdot", "guards", "aux"])
            self.phases.append(_PhaseData(n, variant, step, node, full, comp=comp, flags=flags))
        self._guess()
        self._build()

    # ---- helpers -----------------------------------------------------------
    def table_of(self, z):
        """The gain table (67,) as an expression of the scaled selected gains z (nz,)."""
        return ca.DM(self.table0) + ca.DM(self.P) @ (ca.DM(self.scale) * z)

    def anchors(self, x):
        """Tangential positions (4,) of the contact points at state x (m): the
        no-slip anchors of a phase, taken at its first node."""
        return self.ff.model(x[:9], x[9:])[5]

    def _impact_function(self, k, x_pre_ref):
        """Eq. (5) for the fixed rows that the simulator's impact holds at the
        reference pre-impact state (rows with a positive impulse, the no-slip
        rows, the locked knees). Returns a Function x_pre -> (x_post,
        unilateral impulses (>= 0), separation velocities of the unilateral
        rows left free (>= 0))."""
        ph = self.stride.phases[k]
        names, locked = ph.impact_names, ph.impact_locked
        q, v = x_pre_ref[:9], x_pre_ref[9:]
        _, lam = impact_numeric(self.biped, q, v, names, 0.0, locked=locked, return_impulse=True)
        uni, slip = active_rows([a for a in names if a not in locked])
        eq_knees = [8 + ("knee_r", "knee_l").index(kn) for kn in locked]
        held = [r for r, lam_r in zip(uni, lam[:len(uni)]) if lam_r > 1e-9]
        free = [r for r in uni if r not in held]
        rows = held + list(slip) + eq_knees
        A_ref, _ = self.biped.constraint_rows(q, v, 0.0)
        # drop rows that repeat others (the heel's no-slip row on a flat foot)
        keep = []
        for r in rows:
            trial = keep + [r]
            if np.linalg.matrix_rank(A_ref[trial], tol=1e-8) == len(trial):
                keep.append(r)
        x = ca.SX.sym("x", NX)
        M, _, A, _, _, _, _ = self.ff.model(x[:9], x[9:])
        Ah = A[keep, :]
        vm = x[9:]
        MiAt = ca.solve(M, Ah.T)
        Lam = -ca.solve(Ah @ MiAt, Ah @ vm)            # eq. (5) with the rows held as equalities
        vp = vm + MiAt @ Lam
        imp = ca.vertcat(*[Lam[keep.index(r)] for r in held]) if held else ca.SX(0, 1)
        sep = A[free, :] @ vp if free else ca.SX(0, 1)
        log.debug("phase %d impact rows %s (held %s, free %s)", k, keep, held, free)
        return ca.Function(f"wt_opt_impact{k}", [x], [ca.vertcat(x[:9], vp), imp, sep], ["x_pre"],
                           ["x_post", "impulse", "separation"]), len(held), len(free)

    def _guess(self):
        """Initial guess: each phase replayed with the NLP's own RK4 from the
        simulator's state at its start, at the start gains; the guards that
        end the phases and the guards the path constraints keep."""
        z0 = self.z0
        self.X0, self.T0 = [], []
        log.info("the NLP's initial guess: %d phases, %d nodes", len(self.phases), sum(p.n for p in self.phases))
        for k, (ph, pd) in enumerate(zip(self.stride.phases, self.phases)):
            self.deadline.check(f"the NLP's initial guess was done (phase {k} of {len(self.phases)})")
            hk = ph.duration / pd.n
            xs = [np.asarray(ph.x_start, float)]
            an = np.array(self.anchors(xs[0])).ravel()
            for _ in range(pd.n):
                interrupt.check()  # SIGINT / SIGTERM: stop between kernel calls (exit 130 / 143)
                xs.append(np.array(pd.step(xs[-1], z0, an, hk)).ravel())
            X = np.array(xs).T
            self.X0.append(X)
            self.T0.append(ph.duration)
            G = np.array(pd.node.map(pd.n + 1)(X, z0, an)[0])
            # the ending guard: among the candidates armed in the mode, the one
            # nearest 0 at the simulator's own state at the event (a 'forward'
            # event may end at any force, sliding or forward guard: `sequence`)
            x_end = X[:, -1] if ph.x_end is None else ph.x_end
            G_end = np.array(pd.node(x_end, z0, an)[0]).ravel()
            cand = [c for c in ph.guard_candidates if abs(G_end[c]) < 0.5 * BIG]
            end = np.array([abs(G_end[c]) * self._gscale(ph, c) for c in cand])
            j = int(np.argmin(end)) if cand else -1
            if not cand or end[j] > END_GUARD_TOL:
                near = ""
                if cand:
                    entry, i = GUARDS.name_of(cand[j])
                    near = f"; the nearest, guard {entry}[{i}], is {end[j]:.3g} from 0 (scaled)"
                raise StartGaitError(f"its stride's phase {k} ends at a {ph.end_kind!r} event ({ph.end_detail})"
                                     f" that no guard of the phase's mode expresses{near}; the NLP cannot refine"
                                     " this gait")
            pd.end_guard = cand[j]
            log.debug("phase %d (%s %s): ending guard %s, %.3g (scaled) at the event", k, ph.end_kind,
                      ph.end_detail, GUARDS.name_of(pd.end_guard), end[j])
            # path constraints: guards that the mode arms (not BIG) and that the reference keeps >= 0
            rows = []
            for i in range(NG):
                if np.all(np.abs(G[i]) >= 0.5 * BIG):
                    continue
                if i == pd.end_guard:
                    rows.append(i)
                    continue
                if G[i, 1:-1].min(initial=np.inf) < -1e-6 / self._gscale(ph, i):
                    log.info("phase %d: guard %d is negative on the reference (%.3g): no path constraint",
                             k, i, G[i].min())
                    continue
                rows.append(i)
            pd.guard_rows = rows
            # leading nodes where a guard is still within _LEAD of 0 (a point
            # or knee just released, a force just switched): the constraint
            # is degenerate there and would block IPOPT's steps; a released
            # point's gap acceleration must be >= 0 at the first node instead
            pd.free_lead, pd.lift = {}, []
            for j, i in enumerate(rows):
                if i == pd.end_guard:
                    continue
                small = np.abs(G[i]) * self._gscale(ph, i) < _LEAD
                lead = int(np.argmin(small)) if not small.all() else 0
                if lead > 0 and lead < pd.n // 2:
                    pd.free_lead[j] = lead
                    if i < _CONTACT.stop and not ph.mode.act >> (i - _CONTACT.start) & 1:
                        pd.lift.append(i - _CONTACT.start)
            if ph.impact:
                interrupt.check()
                pd.reset, pd.n_imp, pd.n_sep = self._impact_function(k, X[:, -1])

    def _gscale(self, ph, i):
        act = ph.mode.act
        if i < _CONTACT.stop:
            return _FORCE_SCALE if act >> (i - _CONTACT.start) & 1 else _GAP_SCALE
        if i < _SLIDE_HI.stop:
            return _FORCE_SCALE if self.actuation == Actuation.JOINTS else 1.0
        return _GAP_SCALE

    # ---- the NLP -----------------------------------------------------------
    def _build(self):
        w, lbw, ubw, w0 = [], [], [], []
        g, lbg, ubg = [], [], []
        self._index = {}

        def var(name, shape, lb, ub, init):
            sym = ca.MX.sym(name, *shape)
            start = sum(int(np.prod(v.shape)) for v in w)
            w.append(sym)
            size = int(np.prod(shape))
            lbw.append(np.broadcast_to(lb, shape).ravel(order="F"))
            ubw.append(np.broadcast_to(ub, shape).ravel(order="F"))
            w0.append(np.broadcast_to(init, shape).ravel(order="F"))
            self._index[name] = (start, size, shape)
            return sym

        self._tags = []

        def con(expr, lb, ub, tag=""):
            self._constrain(g, lbg, ubg, expr, lb, ub, tag)

        zlo, zhi = self.sel.z_bounds()
        z = var("z", (self.nz, 1), zlo.reshape(-1, 1), zhi.reshape(-1, 1), self.z0.reshape(-1, 1))
        Xs, Ts = [], []
        for k, pd in enumerate(self.phases):
            lbx = np.full((NX, pd.n + 1), -np.inf)
            ubx = np.full((NX, pd.n + 1), np.inf)
            if k == 0:  # the translation along the ground is free: pin x of the first node
                lbx[0, 0] = ubx[0, 0] = self.X0[0][0, 0]
            Xs.append(var(f"X{k}", (NX, pd.n + 1), lbx, ubx, self.X0[k]))
            Ts.append(var(f"tau{k}", (1, 1), 0.3, 3.0, 1.0))
        period = sum(t * T0 for t, T0 in zip(Ts, self.T0))
        work = 0
        for k, pd in enumerate(self.phases):
            interrupt.check()
            ph = self.stride.phases[k]
            X, T = Xs[k], Ts[k] * self.T0[k]
            hk = T / pd.n
            an = self.anchors(X[:, 0])
            # continuity of RK4 (the phase's own flow), all nodes of the phase at once
            table = self.table_of(z)
            Xn = _rk4(pd.comp.flow.map(pd.n), X[:, :-1], table, an, pd.flags, hk)
            con(Xn - X[:, 1:], 0.0, 0.0, tag=f"rk4_{k}")
            G, Pw = pd.comp.node.map(pd.n + 1)(X, table, an, pd.flags)
            sc = np.array([self._gscale(ph, i) for i in pd.guard_rows])
            rows = [i for i in pd.guard_rows]
            Gs = G[rows, :] * ca.DM(np.repeat(sc[:, None], pd.n + 1, axis=1))
            # path: guards >= 0 at every node; the ending guard = 0 at the last
            ub = np.full((len(rows), pd.n + 1), np.inf)
            lb = np.zeros((len(rows), pd.n + 1))
            # a guard that starts at 0 (the gap of a point or knee held until
            # this node, a release force at its switch) is degenerate there:
            # its first node is left free
            for j, lead in pd.free_lead.items():
                lb[j, :lead] = -np.inf
            je = rows.index(pd.end_guard)
            ub[je, -1] = 0.0
            con(Gs, lb.ravel(order="F"), ub.ravel(order="F"), tag=f"guards{k}")
            if pd.lift:
                _, _, aux0 = pd.full(X[:, 0], z, an)
                con(aux0[[AUX["gdd"].start + i for i in pd.lift]], 0.0, np.inf, tag=f"lift{k}")
            wts = np.ones(pd.n + 1)
            wts[0] = wts[-1] = 0.5
            if self.objective is Objective.FEASIBILITY:
                # the cot of the orbit is still evaluated (not optimised): trapezoid of max(P, 0)
                work = work + hk * ca.sum1(ca.sum2(ca.fmax(Pw, 0) * ca.DM(np.tile(wts, (6, 1)))))
            else:
                work = work + self._slacks(k, pd, Pw, hk, wts, var, con)
            # the reset to the next phase
            xe = X[:, -1]
            if pd.reset is not None:
                xp, imp, sep = pd.reset(xe)
                if pd.n_imp:
                    con(imp, 0.0, np.inf, tag=f"impulse{k}")
                if pd.n_sep:
                    con(sep, 0.0, np.inf, tag=f"separation{k}")
            else:
                xp = xe
            if k + 1 < len(self.phases):
                con(Xs[k + 1][:, 0] - xp, 0.0, 0.0, tag=f"reset{k}")
            else:
                # periodicity, shifted by the stride length along x
                con(xp[1:] - Xs[0][1:, 0], 0.0, 0.0, tag="periodic")
                L = xp[0] - Xs[0][0, 0]
                self.xpost_expr = xp
        self._finish(w, lbw, ubw, w0, g, lbg, ubg, L, period, work, Xs, Ts, z)

    def _slacks(self, k, pd, Pw, hk, wts, var, con):
        """Positive (or absolute) joint work of phase k by slacks: s >= P,
        s >= 0 (and s >= -P for the absolute work), in units of 100 W."""
        P0 = np.array(pd.node.map(pd.n + 1)(self.X0[k], self.z0, np.array(self.anchors(self.X0[k][:, 0])).ravel())[1])
        init = np.maximum(P0 / _POWER_UNIT, 0) if self.objective is Objective.COT else np.abs(P0) / _POWER_UNIT
        S = var(f"S{k}", (6, pd.n + 1), 0.0, np.inf, init)
        con(S - Pw / _POWER_UNIT, 0.0, np.inf, tag=f"slack{k}")
        if self.objective is Objective.COT_ABSOLUTE:
            con(S + Pw / _POWER_UNIT, 0.0, np.inf, tag=f"slack_abs{k}")
        return hk * _POWER_UNIT * ca.sum1(ca.sum2(S * ca.DM(np.tile(wts, (6, 1)))))

    def _constrain(self, g, lbg, ubg, expr, lb, ub, tag: str = "") -> None:
        """Append the constraint lb <= vec(expr) <= ub (bounds broadcast) to g, lbg, ubg, tagged for reports."""
        expr = ca.vec(expr)
        n = expr.shape[0]
        self._tags.append((tag, sum(e.shape[0] for e in g), n))
        g.append(expr)
        lbg.append(np.broadcast_to(lb, (n,)).astype(float))
        ubg.append(np.broadcast_to(ub, (n,)).astype(float))

    def _finish(self, w, lbw, ubw, w0, g, lbg, ubg, L, period, work, Xs, Ts, z):
        def con(expr, lb, ub, tag=""):
            self._constrain(g, lbg, ubg, expr, lb, ub, tag)

        self.L_expr = L
        self.period_expr = period
        if self.speed is not None:
            if self.speed_tol > 0:  # a band: speed - tol <= L / period <= speed + tol
                con(L - (self.speed - self.speed_tol) * period, 0.0, np.inf, tag="speed")
                con(L - (self.speed + self.speed_tol) * period, -np.inf, 0.0, tag="speed")
            else:
                con(L - self.speed * period, 0.0, 0.0, tag="speed")
        con(L, 0.1, np.inf, tag="length")
        cot = work / (self.Mg * L)
        self.w = ca.vertcat(*[ca.vec(v) for v in w])
        self.g = ca.vertcat(*g)
        self.f = cot if self.objective is not Objective.FEASIBILITY else ca.MX(0)
        self.cot_expr = cot
        self.lbw, self.ubw, self.w0 = (np.concatenate(a) for a in (lbw, ubw, w0))
        self.lbg, self.ubg = np.concatenate(lbg), np.concatenate(ubg)
        self.Xs, self.Ts, self.z = Xs, Ts, z
        self.aux_fn = ca.Function("wt_opt_aux", [self.w], [cot, L, period])
        log.info("NLP: %d variables, %d constraints, %d phases, %d nodes", self.w.shape[0], self.g.shape[0],
                 len(self.phases), sum(p.n + 1 for p in self.phases))

    def monodromy(self, wv) -> np.ndarray:
        """The monodromy matrix (18, 18) of the discretised stride at wv (`monodromy.monodromy`)."""
        return monodromy(self, wv)

    def floquet_max(self, wv) -> float:
        """Largest |Floquet multiplier| of the discretised stride at wv (`monodromy.floquet_max`)."""
        return floquet_max(self, wv)

    def unpack(self, wv, name):
        start, size, shape = self._index[name]
        return np.asarray(wv[start:start + size]).reshape(shape, order="F")

    def violation(self, gv) -> float:
        gv = np.asarray(gv).ravel()
        return float(max(np.max(self.lbg - gv, initial=0.0), np.max(gv - self.ubg, initial=0.0)))

    def constraint_function(self) -> ca.Function:
        return ca.Function("wt_opt_g", [self.w], [self.g])

    def solve(self, *, max_iter: int = 50, tol: float = 1e-6, callback=None, print_level: int = 0,
              max_time: float | None = None) -> NLPSolution:
        """Run IPOPT on the NLP (`ipopt.solve`)."""
        return solve(self, max_iter=max_iter, tol=tol, callback=callback, print_level=print_level, max_time=max_time)

    def solution(self, wv, *, status="initial", success=False, iterations=0, lam_g=None) -> NLPSolution:
        with interrupt.native_section():
            cot, L, T = (float(v) for v in self.aux_fn(wv))
            gv = np.array(ca.Function("g", [self.w], [self.g])(wv)).ravel()
        z = self.unpack(wv, "z").ravel()
        return NLPSolution(
            status=status, success=success, gains=self.sel.from_z(z),
            durations=np.array([self.unpack(wv, f"tau{k}").item() * self.T0[k] for k in range(len(self.phases))]),
            X=[self.unpack(wv, f"X{k}") for k in range(len(self.phases))], objective=cot, period=T,
            stride_length=L, iterations=iterations, w=wv, lam_g=lam_g, max_violation=self.violation(gv))


def _rk4(flow, x, table, anchors, flags, h):
    """One classical RK4 step of xdot = flow(x, table, anchors, flags) of
    length h, s; x (18,) or (18, n) with a mapped flow."""
    k1 = flow(x, table, anchors, flags)
    k2 = flow(x + h / 2 * k1, table, anchors, flags)
    k3 = flow(x + h / 2 * k2, table, anchors, flags)
    k4 = flow(x + h * k3, table, anchors, flags)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
