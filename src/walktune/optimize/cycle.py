"""The gait's limit cycle as one multiple-shooting node: the values and exact derivatives that
`walktune optimize --form cycle` optimises over (`CycleProblem`).

The variables are x = (u, z): u (n,) the selected gains, scaled as
`GainSelection.to_z` (value / scale; angles in radians), and z (dim,) the
stride's start, the reduced coordinates of the post-impact state at a right
heel strike (`walktune.stability.return_map.BipedReturnMap`'s chart). One
traced stride from (z, g) gives, exactly (`walktune.stability.sensitivity.
stride.stride_jacobian` with the gains' directions as extra columns, the
phases' tangents replayed through each event's saltation matrix):

- the closure c(z, g) = P(z, g) - z = 0 (dim equalities): dc/dz = A - I,
  dc/dg = B (A = dP/dz, B = dP/dg; one node per stride, the phase durations
  fixed by the events);
- the speed v = d / T (the stride's distance over its period), dv = (T dd -
  d dT) / T^2, bounded to |v - v*| <= tol;
- the objective cot_positive over the stride (eq. (15)'s positive joint
  power, the simulator's trapezoid, over M g d) with its tangent;
- the stability constraint rho(A) <= bound, rho the spectral radius of A =
  dP/dz at (z, g) (the Floquet multipliers at the fixed point). Its gradient,
  where the leading eigenvalue lam (A v = lam v, w^H A = lam w^H) is simple:
  d rho = Re(conj(lam) / |lam| w^H dA v / (w^H v)). The second derivatives
  w^H (d A / d x_k) v are not integrated; by the symmetry of P's second
  derivatives (d^2 P / dz_j dx_k = d^2 P / dx_k dz_j on a fixed mode
  sequence) w^H (dA/dx_k) v = w^H (D_v J)[:, k], the derivative of the
  whole Jacobian J = [B | A] along the eigenvector v in z. With v = a + i b
  that is two central differences, (J(z + h a) - J(z - h a)) / 2h and
  likewise for b (one when lam is real): four exact stride Jacobians for
  every column at once, O(h^2), instead of two per variable. The spectral
  radius itself is the constraint (not a surrogate): the stride's map has 6
  reduced coordinates, its eigen-decomposition is exact and cheap, and
  Hassan & Hubicki (2025, "Single-stage optimization of open-loop stable
  limit cycles with smooth, symbolic derivatives") bound it through a Schur
  decomposition held as NLP variables, which needs the same dA and is meant
  for eigenvalues that collide; here a collision of the leading pair with
  another eigenvalue makes rho non-smooth, and the solver sees a kink.

A stride whose events (the traced event sequence) differ from the start's,
that falls, or does not reach the section, is rejected (`CyclePoint.ok`
False, with the reason): the solver then shortens its step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from walktune.errors import SimulationError
from walktune.optimize.selection import GainSelection
from walktune.stability.return_map import BipedReturnMap
from walktune.stability.sensitivity.gradients import gain_directions
from walktune.stability.sensitivity.saltation import GrazingEvent
from walktune.stability.sensitivity.stride import EventsChanged, StrideJacobian, stride_jacobian

__all__ = ["FD_STEP", "CyclePoint", "CycleProblem", "directional_derivative", "leading_eigen", "rho_gradient"]

#: the central-difference step of the eigenvector's directional derivative of the stride Jacobian (in units of
#: z, the eigenvector normalised to unit length): truncation O(h^2) ~ 1e-10 against event-location noise
FD_STEP = 1e-5


@dataclass(frozen=True)
class CyclePoint:
    """One traced stride at x = (u, z). ok: the stride reached the section
    with the start's events (else reason); cot: cot_positive over the
    stride; speed (m/s), period (s), distance (m); closure (dim,): P(z, g) -
    z; rho: the spectral radius of A; jacobian: the rows d (cot, closure,
    speed) / dx ((2 + dim, n + dim)); A (dim, dim); events: the traced
    event kinds; J: the stride's `StrideJacobian` (None when not ok); blocks: with more than one node
    (`walktune.optimize.cycle_steps`), per node its map's [B | A] (dim, n + dim), A then the monodromy."""

    x: np.ndarray
    ok: bool
    reason: str = ""
    cot: float = math.nan
    speed: float = math.nan
    period: float = math.nan
    distance: float = math.nan
    closure: np.ndarray = field(default_factory=lambda: np.zeros(0))
    rho: float = math.nan
    jacobian: np.ndarray | None = None
    A: np.ndarray | None = None
    events: tuple = ()
    J: StrideJacobian | None = None
    blocks: tuple = ()


def leading_eigen(A: np.ndarray) -> tuple[complex, np.ndarray, np.ndarray]:
    """(lam, v, w): the eigenvalue of largest modulus of A (of a conjugate pair the one with Im >= 0), its right
    eigenvector v (A v = lam v, |v| = 1) and left one w (w^H A = lam w^H)."""
    lam, vl, vr = scipy.linalg.eig(A, left=True, right=True)
    mod = np.abs(lam)
    top = np.flatnonzero(mod >= mod.max() * (1 - 1e-12))
    i = int(top[np.argmax(lam[top].imag)])
    v = vr[:, i] / np.linalg.norm(vr[:, i])
    return complex(lam[i]), v, vl[:, i]


def rho_gradient(lam: complex, v: np.ndarray, w: np.ndarray, DJ_re: np.ndarray, DJ_im: np.ndarray | None
                 ) -> np.ndarray:
    """d rho along each column of J from the derivatives of J along Re v and Im v (module docstring):
    Re(conj(lam) / |lam| w^H (DJ_re + i DJ_im) / (w^H v)); DJ_im None: a real v."""
    DJ = DJ_re.astype(complex) if DJ_im is None else DJ_re + 1j * DJ_im
    dlam = (np.conj(w) @ DJ) / (np.conj(w) @ v)
    return np.real(np.conj(lam) / abs(lam) * dlam)


class CycleProblem:
    """The node's values and derivatives (module docstring). P0: the start gait's `BipedReturnMap` (its chart and
    period guess are kept; the gains change); events: the start stride's event kinds (`StrideJacobian.events`),
    None: taken from the first evaluation. The gains are `selection` of `gains` (flat units); x = (u, z)."""

    #: shooting nodes per stride (one: the stride's start; `walktune.optimize.cycle_steps`: one per step)
    nodes = 1

    def __init__(self, *, P0: BipedReturnMap, gains, selection: GainSelection, events: tuple | None = None,
                 fd_step: float = FD_STEP, cache: int = 8):
        self.P0, self.base, self.sel = P0, gains, selection
        self.n, self.dim = len(selection.names), P0.dim
        self.events = events
        self.fd_step = fd_step
        # d flat value / d u: the scale in SI (gains) or degrees per radian (angles, scale 1)
        self.dflat = np.where(selection.angle, np.degrees(selection.scale), selection.scale)
        self.Wg = gain_directions(gains, selection.names)  # the gain table is linear in the values: constant
        self._cache: dict[bytes, CyclePoint] = {}
        self._size = cache
        self.evaluations = 0
        self.rejected: list[str] = []

    # variables ----------------------------------------------------------------
    def x0(self, z: np.ndarray) -> np.ndarray:
        """The start: the selection's start gains and the stride start z (dim,)."""
        return np.r_[self.sel.to_z(self.sel.start), np.asarray(z, float)]

    @property
    def nz(self) -> int:
        """The node states' size in x (every node's reduced coordinates)."""
        return self.nodes * self.dim

    def split(self, x) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, float)
        return x[:self.n], x[self.n:]

    def stride_start(self, x) -> np.ndarray:
        """(dim,): the stride's start in x (its first node)."""
        return np.asarray(x, float)[self.n:self.n + self.dim]

    def on_cycle(self, x, z) -> np.ndarray:
        """x's gains with the stride starting at z (dim,): here x's gains and z."""
        return np.r_[np.asarray(x, float)[:self.n], z]

    def gains_at(self, x):
        """The `Gains` at x."""
        return self.sel.gains(self.base, self.sel.from_z(self.split(x)[0]))

    def map_at(self, x) -> BipedReturnMap:
        """The stride map with the gains at x, on the start's chart."""
        P = self.P0
        return BipedReturnMap(biped=P.biped, gains=self.gains_at(x), actuation=P.actuation, q_ref=P.coords.q_ref,
                              qdot_ref=P.coords.qdot_ref, period_guess=P.period_guess, section=P.section,
                              slope=P.slope)

    def full_state(self, x) -> np.ndarray:
        """(18,): the full post-impact state of the stride's start z."""
        q, qd = self.P0.coords.full(self.split(x)[1])
        return np.r_[q, qd]

    # values and first derivatives ----------------------------------------------
    def _trace(self, x, *, work: bool) -> StrideJacobian:
        """The stride's exact Jacobian at x with the gains' columns; `EventsChanged` before the replay when its
        events are not the start's (the replay of another mode sequence would compile its tangent kernels)."""
        u, z = self.split(x)
        return stride_jacobian(self.map_at(x), z, extra_W=self.Wg, work=work, expect=self.events)

    def evaluate(self, x) -> CyclePoint:
        """The stride at x (cached for the last few x)."""
        x = np.asarray(x, float)
        key = x.tobytes()
        if key in self._cache:
            return self._cache[key]
        self.evaluations += 1
        pt = self._compute(x)
        if not pt.ok:
            self.rejected.append(pt.reason)
        if len(self._cache) >= self._size:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = pt
        return pt

    def _compute(self, x: np.ndarray) -> CyclePoint:
        """The stride at x, uncached (a rejected one with its reason)."""
        try:
            return self._point(x, self._trace(x, work=True))
        except EventsChanged as exc:
            assert self.events is not None
            return CyclePoint(x, False, "the stride's events changed: " + _difference(exc.kinds, self.events),
                              events=exc.kinds)
        except (SimulationError, GrazingEvent, ArithmeticError, np.linalg.LinAlgError) as exc:
            return CyclePoint(x, False, f"the stride fails: {exc}")

    def _point(self, x, J: StrideJacobian) -> CyclePoint:
        c = J.crossing
        if not c.ok:
            return CyclePoint(x, False, f"the stride does not reach the section: {c.reason}")
        if self.events is None:
            self.events = J.events
        if J.events != self.events:
            return CyclePoint(x, False, "the stride's events changed: " + _difference(J.events, self.events),
                              events=J.events)
        dim, n = self.dim, self.n
        u, z = self.split(x)
        ex, wk = J.extra, J.work
        assert ex is not None and wk is not None and c.q is not None
        rows = list(self.P0.coords.q_ind) + [9 + i for i in self.P0.coords.qd_ind]
        B = ex[rows] * self.dflat  # d P / d u
        T, d = float(c.period), float(c.q[0] - self.P0.coords.q_ref[0])
        dT = np.r_[ex[18] * self.dflat, J.dperiod]
        dd = np.r_[ex[0] * self.dflat, J.dstate[0]]
        dcot = np.r_[wk["dcot_positive"][dim:] * self.dflat, wk["dcot_positive"][:dim]]
        jac = np.zeros((2 + dim, n + dim))
        jac[0] = dcot
        jac[1:1 + dim, :n] = B
        jac[1:1 + dim, n:] = J.A - np.eye(dim)
        jac[1 + dim] = (dd * T - d * dT) / T ** 2
        rho = float(np.abs(np.linalg.eigvals(J.A)).max())
        return CyclePoint(x, True, "", float(wk["cot_positive"]), d / T, T, d, c.z - z, rho, jac, J.A, J.events, J)

    def rho_jacobian(self, x) -> np.ndarray:
        """d rho / dx (n + dim,) at x (module docstring: four more exact stride Jacobians, two for a real
        leading eigenvalue). ArithmeticError when a shifted stride changes its events."""
        pt = self.evaluate(x)
        if not pt.ok or pt.A is None or pt.jacobian is None:
            raise ArithmeticError(f"d rho at a rejected point: {pt.reason}")
        lam, v, w = leading_eigen(pt.A)
        real = abs(lam.imag) <= 1e-12 * max(abs(lam), 1e-300)
        dirs = [v.real] if real else [v.real, v.imag]
        J0 = np.c_[pt.jacobian[1:1 + self.dim, :self.n], pt.A]
        DJ = [self._derivative_along(x, d, J0) for d in dirs]
        return rho_gradient(lam, v, w, DJ[0], None if real else DJ[1])

    def _derivative_along(self, x, d: np.ndarray, J0: np.ndarray) -> np.ndarray:
        """d [B | A] / d eps at z + eps d: the central difference of step fd_step; where a side's stride changes
        its events (x sits near a switch of the gait), the one-sided difference of the other side (O(h)), and
        then steps 10 and 100 times shorter. ArithmeticError when none keeps the events."""
        x = np.asarray(x, float)  # J0: [B | A] at x

        def shifted(s: float) -> np.ndarray | None:
            xs = x.copy()
            xs[self.n:] += s * d
            return _full_jacobian(self, xs)

        return directional_derivative(shifted, J0, self.fd_step)


def directional_derivative(shifted, J0: np.ndarray, fd_step: float) -> np.ndarray:
    """d J / d eps along a direction (`CycleProblem._derivative_along`): shifted(s) is J at the start shifted by s
    times the direction (None when that stride changes its events), J0 J at the start. The central difference of
    step fd_step; where one side changes its events, the one-sided difference of the other (O(h)); then steps
    10 and 100 times shorter. ArithmeticError when none keeps the events."""
    for h in (fd_step, fd_step / 10, fd_step / 100):
        sides = [shifted(sign * h) for sign in (1, -1)]
        if sides[0] is not None and sides[1] is not None:
            return (sides[0] - sides[1]) / (2 * h)
        if sides[0] is not None:
            return (sides[0] - J0) / h
        if sides[1] is not None:
            return (J0 - sides[1]) / h
    raise ArithmeticError("d rho: every stride shifted along the leading eigenvector changes its events")


def _full_jacobian(prob: CycleProblem, xs: np.ndarray) -> np.ndarray | None:
    """[B | A] (dim, n + dim) of the stride at xs, None when its events differ from the start's."""
    try:
        J = prob._trace(xs, work=False)  # EventsChanged (a SimulationError) when its events differ
    except (SimulationError, GrazingEvent):
        return None
    if J.events != prob.events or J.extra is None or not J.crossing.ok:
        return None
    rows = list(prob.P0.coords.q_ind) + [9 + i for i in prob.P0.coords.qd_ind]
    return np.c_[J.extra[rows] * prob.dflat, J.A]


def _difference(got: tuple, want: tuple) -> str:
    """Where two event sequences part first, in words."""
    for k, (a, b) in enumerate(zip(got, want)):
        if a != b:
            return f"event {k + 1} is {a}, the start's {b}"
    return f"{len(got)} events, the start's {len(want)}"
