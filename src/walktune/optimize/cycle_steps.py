"""The gait's limit cycle as two shooting nodes, one at each heel strike (`StepCycleProblem`): what
`walktune optimize --form cycle --nodes 2` optimises over.

The variables are x = (u, z_1, z_2): u the selected gains (as `cycle.CycleProblem`), z_1 the reduced
coordinates of the post-impact state at a right heel strike and z_2 those of the state at the next left heel
strike, mirrored (`walktune.stability.coordinates.mirror`; the same chart,
`walktune.stability.return_map.BipedReturnMap`'s section 'step'). Each node's map is the step map G (a right
heel strike to the next left one, mirrored): the biped and its controller are left-right symmetric (one gain
table for both legs, level or uniformly sloped ground), so the step after the left strike is the mirror image
of G from the mirrored state, and the stride map is P = G o G. One traced step from (z_k, g) and its replay
(`walktune.stability.sensitivity.stride.stride_jacobian` on the step section, the gains' directions as extra
columns) give the step's exact Jacobian [B_k | A_k] = [dG/dg | dG/dz] at z_k, its time T_k, distance d_k and
positive joint work W_k with their tangents. The phase durations stay fixed by the events. Then:

- the closures G(z_1, g) - z_2 = 0 and G(z_2, g) - z_1 = 0 (2 dim equalities; rows B_k, A_k and -I);
- the speed over the stride v = (d_1 + d_2) / (T_1 + T_2), bounded to |v - v*| <= tol;
- the objective cot_positive over the stride, (W_1 + W_2) / (M g (s_1 + s_2)) (s_k the torso CoM's path along
  the ground, as the one node's `stride._work`);
- the stability constraint rho(A_2 A_1) <= bound: A_2 A_1 is the stride's monodromy (dP/dz at z_1, the chain
  rule through the left strike), its eigenvalues the Floquet multipliers. Its gradient by the product rule:
  d(A_2 A_1) = dA_2 A_1 + A_2 dA_1, so with lam, v, w the leading eigenvalue and its right and left
  eigenvectors of A_2 A_1, d lam = (w^H dA_2 (A_1 v) + (w^H A_2) dA_1 v) / (w^H v), and each term
  w_k^H (dA_k / dx) v_k by the same directional-derivative trick as `cycle` (the symmetry of G's second
  derivatives: w_k^H (D_{v_k} [B_k | A_k]), central differences of the step's exact Jacobian along Re v_k and
  Im v_k in z_k): eight traced half-strides, four strides' worth, as the one node's four strides.

A step whose events differ from the start's step at that node, that falls or misses the section, is rejected
(`CyclePoint.ok` False, with the reason), as the one node's stride.

G o G is not P to the bit: the second node's chart re-solves the held contacts' dependent coordinates from their
constraints (`ReducedCoordinates.full`), which takes out their drift over the step that the stride's one rollout
keeps (about 1e-8 on the benchmark's gaits). So the stride map's fixed point z* leaves the closure G(G(z*)) - z*
at about 1e-8, and `StepCycleProblem.on_cycle` puts a limit cycle onto the two nodes' own (Newton on the
closures).
"""
from __future__ import annotations

import numpy as np

from walktune.errors import SimulationError
from walktune.optimize.cycle import (CyclePoint, CycleProblem, directional_derivative, leading_eigen,
                                     _difference)
from walktune.stability.sensitivity.saltation import GrazingEvent
from walktune.stability.sensitivity.stride import (EventsChanged, StrideJacobian, _crossing_rows, crossing,
                                                   stride_jacobian)

__all__ = ["CLOSURE_NEWTON", "CLOSURE_TOL", "NODE_COUNTS", "StepCycleProblem", "cycle_problem"]

#: the node counts per stride `cycle_problem` builds: 1 (the stride's start) and 2 (each heel strike)
NODE_COUNTS = (1, 2)
#: `StepCycleProblem.on_cycle`: the closures' bound (reduced units; the maps' event-location noise is about 1e-11)
#: and Newton's steps at most (from the stride's fixed point the closure is about 1e-8: one step)
CLOSURE_TOL = 1e-10
CLOSURE_NEWTON = 3


def cycle_problem(*, nodes: int = 1, **kwargs) -> CycleProblem:
    """The limit-cycle problem with `nodes` shooting nodes per stride (`NODE_COUNTS`); kwargs: `CycleProblem`'s."""
    if nodes not in NODE_COUNTS:
        raise ValueError(f"nodes {nodes}: the cycle form has {' or '.join(map(str, NODE_COUNTS))} nodes per stride")
    return CycleProblem(**kwargs) if nodes == 1 else StepCycleProblem(**kwargs)


def _block(prob: StepCycleProblem, J: StrideJacobian) -> np.ndarray:
    """[B | A] (dim, n + dim) of a traced step: d G / d u (the gains' columns on the crossing's mirrored rows) and
    d G / d z."""
    assert J.extra is not None
    return np.c_[J.extra[_crossing_rows(prob.G0)] * prob.dflat, J.A]


class _Step:
    """One node's traced step (with its work): [B | A] (dim, n + dim); T (s), d (m, the crossing's x), with their
    gradients (n + dim,) over (u, z_k); W (J) and s (m, the path `stride._work` divides by), with theirs; the
    closure's G(z_k); the traced event kinds."""

    def __init__(self, prob: StepCycleProblem, J: StrideJacobian):
        dim, dflat = prob.dim, prob.dflat
        c, ex, wk = J.crossing, J.extra, J.work
        assert ex is not None and c.q is not None and wk is not None
        self.BA = _block(prob, J)
        self.A, self.Gz, self.events = J.A, c.z, J.events
        self.T, self.dT = float(c.period), np.r_[ex[18] * dflat, J.dperiod]
        self.d, self.dd = float(c.q[0] - prob.P0.coords.q_ref[0]), np.r_[ex[0] * dflat, J.dstate[0]]
        self.W, self.dW = float(wk["work"]), np.r_[wk["dwork"][dim:] * dflat, wk["dwork"][:dim]]
        self.s, self.ds = float(wk["distance"]), np.r_[wk["ddistance"][dim:] * dflat, wk["ddistance"][:dim]]


class StepCycleProblem(CycleProblem):
    """The two nodes' values and derivatives (module docstring); x = (u, z_1, z_2). events: per node the start
    step's event kinds (None: taken from the first evaluation); the rest as `CycleProblem`."""

    nodes = 2

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.G0 = self.P0.with_section("step")

    def node_states(self, x) -> np.ndarray:
        """(nodes, dim): z_1, z_2 of x."""
        return self.split(x)[1].reshape(self.nodes, self.dim)

    def step_map_at(self, x):
        """The step map G with the gains at x."""
        return self.map_at(x).with_section("step")

    def x0(self, z: np.ndarray) -> np.ndarray:
        """The selection's start gains, the stride's start z and z_2 = G(z) (its left strike, mirrored)."""
        return self.on_cycle(np.r_[self.sel.to_z(self.sel.start), np.zeros(self.nz)], z)

    def on_cycle(self, x, z) -> np.ndarray:
        """x's gains on the two nodes' own limit cycle near the stride's start z (dim,; the stride map's fixed
        point): from z_1 = z, z_2 = G(z), Newton on the closures with the gains held (the nodes' exact rows A_k
        and -I) until they are at most `CLOSURE_TOL` (at most `CLOSURE_NEWTON` steps; G o G is not P to the bit,
        module docstring). NaN in z_2 when G(z) does not cross; the last iterate when a step is rejected."""
        x = np.asarray(x, float)
        g = crossing(self.step_map_at(x), np.asarray(z, float))
        xk = np.r_[x[:self.n], z, g.z if g.ok else np.full(self.dim, np.nan)]
        for _ in range(CLOSURE_NEWTON):
            pt = self.evaluate(xk)
            if not pt.ok or pt.jacobian is None or np.abs(pt.closure).max() <= CLOSURE_TOL:
                break
            dz = np.linalg.solve(pt.jacobian[1:1 + self.nz, self.n:], -pt.closure)
            xk = np.r_[xk[:self.n], xk[self.n:] + dz]
        return xk

    def full_state(self, x) -> np.ndarray:
        """(18,): the full post-impact state of the stride's start z_1."""
        q, qd = self.P0.coords.full(self.stride_start(x))
        return np.r_[q, qd]

    def _trace_step(self, x, k: int, z, *, work: bool) -> StrideJacobian:
        """Node k's step from z with x's gains: its exact Jacobian with the gains' columns; `EventsChanged`
        before the replay when its events are not node k's start's."""
        expect = None if self.events is None else self.events[k]
        return stride_jacobian(self.step_map_at(x), z, extra_W=self.Wg, work=work, expect=expect)

    def _compute(self, x: np.ndarray) -> CyclePoint:
        if not np.all(np.isfinite(x)):
            return CyclePoint(x, False, "a node's state is not finite (its step did not cross)")
        steps = []
        for k, z in enumerate(self.node_states(x)):
            try:
                J = self._trace_step(x, k, z, work=True)
            except EventsChanged as exc:
                assert self.events is not None
                return CyclePoint(x, False, f"step {k + 1}'s events changed: " + _difference(exc.kinds, self.events[k]),
                                  events=exc.kinds)
            except (SimulationError, GrazingEvent, ArithmeticError, np.linalg.LinAlgError) as exc:
                return CyclePoint(x, False, f"step {k + 1} fails: {exc}")
            if not J.crossing.ok:
                return CyclePoint(x, False, f"step {k + 1} does not reach the section: {J.crossing.reason}")
            if self.events is not None and J.events != self.events[k]:
                return CyclePoint(x, False, f"step {k + 1}'s events changed: " + _difference(J.events, self.events[k]),
                                  events=J.events)
            steps.append(_Step(self, J))
        if self.events is None:
            self.events = tuple(s.events for s in steps)
        return self._assemble(x, steps)

    def _scatter(self, k: int, row: np.ndarray) -> np.ndarray:
        """A gradient over (u, z_k) (n + dim,) as one over x (n + nz,)."""
        n, dim = self.n, self.dim
        out = np.zeros(n + self.nz)
        out[:n] = row[:n]
        out[n + k * dim:n + (k + 1) * dim] = row[n:]
        return out

    def _assemble(self, x, steps: list[_Step]) -> CyclePoint:
        """The stride's values and their Jacobian rows from its nodes' steps (module docstring)."""
        n, dim, K = self.n, self.dim, self.nodes
        zs = self.node_states(x)
        T, d = sum(s.T for s in steps), sum(s.d for s in steps)
        W, path = sum(s.W for s in steps), sum(s.s for s in steps)
        dT = sum(self._scatter(k, s.dT) for k, s in enumerate(steps))
        dd = sum(self._scatter(k, s.dd) for k, s in enumerate(steps))
        dW = sum(self._scatter(k, s.dW) for k, s in enumerate(steps))
        dpath = sum(self._scatter(k, s.ds) for k, s in enumerate(steps))
        Mg = self.P0.biped.params.M * self.P0.biped.params.g
        jac = np.zeros((2 + self.nz, n + self.nz))
        jac[0] = (dW * path - W * dpath) / (Mg * path ** 2)  # cot = W / (M g s), eq. (15)'s positive power
        closure = np.zeros(self.nz)
        for k, s in enumerate(steps):  # G(z_k) - z_k+1 (cyclic)
            r = slice(1 + k * dim, 1 + (k + 1) * dim)
            jac[r] = np.vstack([self._scatter(k, row) for row in s.BA])
            nxt = (k + 1) % K
            jac[r, n + nxt * dim:n + (nxt + 1) * dim] -= np.eye(dim)
            closure[k * dim:(k + 1) * dim] = s.Gz - zs[nxt]
        jac[1 + self.nz] = (dd * T - d * dT) / T ** 2
        M = np.eye(dim)
        for s in steps:
            M = s.A @ M  # the monodromy A_K ... A_1
        rho = float(np.abs(np.linalg.eigvals(M)).max())
        events = tuple(e for s in steps for e in s.events)
        return CyclePoint(x, True, "", W / (Mg * path), d / T, T, d, closure, rho, jac, M, events, None,
                          tuple(s.BA for s in steps))

    def rho_jacobian(self, x) -> np.ndarray:
        """d rho / dx (n + nz,) at x by the product rule (module docstring); ArithmeticError when a shifted step
        changes its events."""
        pt = self.evaluate(x)
        if not pt.ok or pt.A is None:
            raise ArithmeticError(f"d rho at a rejected point: {pt.reason}")
        n = self.n
        A = [BA[:, n:] for BA in pt.blocks]
        lam, v, w = leading_eigen(pt.A)
        real = abs(lam.imag) <= 1e-12 * max(abs(lam), 1e-300)
        vs = [v]  # v_k = A_k-1 ... A_1 v
        for Ak in A[:-1]:
            vs.append(Ak @ vs[-1])
        wh = [np.conj(w)]  # w_k^H = w^H A_K ... A_k+1
        for Ak in A[:0:-1]:
            wh.insert(0, wh[0] @ Ak)
        dlam = np.zeros(n + self.nz, complex)
        for k, zk in enumerate(self.node_states(x)):
            DJ = self._derivative_along_node(x, k, zk, vs[k].real, pt.blocks[k])
            if not real:
                DJ = DJ + 1j * self._derivative_along_node(x, k, zk, vs[k].imag, pt.blocks[k])
            dlam += _scatter_complex(self, k, wh[k] @ DJ)
        dlam /= np.conj(w) @ v
        return np.real(np.conj(lam) / abs(lam) * dlam)

    def _derivative_along_node(self, x, k: int, zk: np.ndarray, d: np.ndarray, J0: np.ndarray) -> np.ndarray:
        """d [B_k | A_k] / d eps at z_k + eps d (`cycle.directional_derivative` along d / |d|, times |d|)."""
        size = float(np.linalg.norm(d))
        if size == 0.0:
            return np.zeros_like(J0)
        unit = d / size

        def shifted(s: float) -> np.ndarray | None:
            try:
                J = self._trace_step(x, k, zk + s * unit, work=False)
            except (SimulationError, GrazingEvent):
                return None
            if J.extra is None or not J.crossing.ok or (self.events is not None and J.events != self.events[k]):
                return None
            return _block(self, J)

        return size * directional_derivative(shifted, J0, self.fd_step)


def _scatter_complex(prob: StepCycleProblem, k: int, row: np.ndarray) -> np.ndarray:
    """`StepCycleProblem._scatter` of a complex row."""
    return prob._scatter(k, row.real) + 1j * prob._scatter(k, row.imag)
