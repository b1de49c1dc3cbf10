"""The integrators' numerics built from the plant's flow: RK4 steps and
embedded Runge-Kutta pairs' steps as CasADi functions (compiled into each library).

The stage functions (`eval`: xdot, guards, aux; `fq`: dz/dt of z = (x, work
integrals)) stay SX; the steps compose them in MX. The fixed-step RK4
`step`, `probe` (a step, then the guards and aux at its end: event
location) and `multi` (`MULTI` steps per call); the adaptive steps of an
embedded FSAL pair, one builder (`embedded_step`) for two tableaus
(`EmbeddedPair`): the `dp` step (Dormand-Prince 5(4), `DORMAND_PRINCE`;
`walktune/codegen/driver.c` drives it) and the sampled controller's `bs`
step of the held flow (Bogacki-Shampine 3(2), `BOGACKI_SHAMPINE`;
`walktune/codegen/driver_hold.c`), both in the driver's one adaptive loop
(`driver_loop.h`).
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import casadi as ca

from walktune.plant.aux import NQ, work_rates
from walktune.plant.layout import NX, P

__all__ = ["BOGACKI_SHAMPINE", "BS_A", "BS_B", "BS_C", "BS_E", "DORMAND_PRINCE", "DP_A", "DP_B", "DP_C", "DP_E",
           "MULTI", "NZ", "EmbeddedPair", "bogacki_shampine", "dormand_prince", "embedded_step", "rk4"]

NZ = NX + NQ
#: RK4 steps per call of the `multi` kernels; column k of their outputs is
#: (state after step k+1, guards and aux at the state before it). The
#: driver's fixed steps keep their rule: runs of MULTI whole steps of dt
#: where every guard is armed (driver_fixed.c's io.multi, `SimOptions.multi_step`;
#: the kernel itself no longer runs)
MULTI = 16

@dataclass(frozen=True)
class EmbeddedPair:
    """An explicit embedded FSAL Runge-Kutta pair of s stages: its Butcher
    tableau in exact rationals (`walktune.codegen.integrator.embedded_step`
    builds its step). kernel: the step kernel's name, wt_<kernel>_<variant>;
    order: the order p of the solution b (the step's z_next; the embedded
    solution b_hat has order p - 1); c (s,): the nodes; a (s - 1 rows, row i
    with i entries): the stage matrix below its diagonal, rows 0 .. s - 2
    (row s - 1 is b: FSAL, the last stage is dz/dt at z_next); b (s - 1,):
    the weights of z_next (the last stage's is 0); b_hat (s,): the embedded
    solution's weights; error_sign: the error estimate's weights are
    error_sign * (b - b_hat) (the sign each kernel was built with; the
    driver's norm squares it)."""

    kernel: str
    order: int
    c: tuple[Fraction, ...]
    a: tuple[tuple[Fraction, ...], ...]
    b: tuple[Fraction, ...]
    b_hat: tuple[Fraction, ...]
    error_sign: int

    @property
    def stages(self) -> int:
        """s, the number of stages (the columns of the step's `stages`)."""
        return len(self.c)

    @property
    def e(self) -> tuple[Fraction, ...]:
        """The error estimate's weights (s,): error_sign * (b - b_hat), b with the FSAL stage's 0."""
        return tuple(self.error_sign * (bj - bh) for bj, bh in zip((*self.b, Fraction(0)), self.b_hat, strict=True))


def _q(*values: str | int) -> tuple[Fraction, ...]:
    return tuple(Fraction(v) for v in values)


#: Dormand-Prince 5(4) (J. R. Dormand, P. J. Prince, "A family of embedded
#: Runge-Kutta formulae", J. Comput. Appl. Math. 6 (1980) 19-26; the
#: coefficients of Hairer, Norsett & Wanner, Table II.5.2; scipy's RK45):
#: the error weights b_hat - b, as scipy's RK45 E
DORMAND_PRINCE = EmbeddedPair(
    kernel="dp", order=5,
    c=_q(0, "1/5", "3/10", "4/5", "8/9", 1, 1),
    a=((), _q("1/5"), _q("3/40", "9/40"), _q("44/45", "-56/15", "32/9"),
       _q("19372/6561", "-25360/2187", "64448/6561", "-212/729"),
       _q("9017/3168", "-355/33", "46732/5247", "49/176", "-5103/18656")),
    b=_q("35/384", 0, "500/1113", "125/192", "-2187/6784", "11/84"),
    b_hat=_q("5179/57600", 0, "7571/16695", "393/640", "-92097/339200", "187/2100", "1/40"),
    error_sign=-1)
#: Bogacki-Shampine 3(2) (P. Bogacki, L. F. Shampine, "A 3(2) pair of
#: Runge-Kutta formulas", Appl. Math. Lett. 2 (1989) 321-325; scipy's RK23):
#: the error weights b - b_hat (scipy's RK23 E negated)
BOGACKI_SHAMPINE = EmbeddedPair(
    kernel="bs", order=3,
    c=_q(0, "1/2", "3/4", 1),
    a=((), _q("1/2"), _q(0, "3/4")),
    b=_q("2/9", "1/3", "4/9"),
    b_hat=_q("7/24", "1/4", "1/3", "1/8"),
    error_sign=1)


def _floats(row: tuple[Fraction, ...]) -> tuple[float, ...]:
    return tuple(float(v) for v in row)


#: the pairs' tableaus as floats (each entry the double nearest its rational): nodes, stage matrix,
#: weights, error weights
DP_C, DP_B, DP_E = _floats(DORMAND_PRINCE.c), _floats(DORMAND_PRINCE.b), _floats(DORMAND_PRINCE.e)
DP_A = tuple(_floats(row) for row in DORMAND_PRINCE.a)
BS_C, BS_B, BS_E = _floats(BOGACKI_SHAMPINE.c), _floats(BOGACKI_SHAMPINE.b), _floats(BOGACKI_SHAMPINE.e)
BS_A = tuple(_floats(row) for row in BOGACKI_SHAMPINE.a)


def rk4(name: str, fq: ca.Function, full: ca.Function) -> tuple[ca.Function, ca.Function, ca.Function]:
    """(step, multi, probe) of the classical RK4 with the stage functions
    full (x, p -> xdot, guards, aux) and fq (x, p -> dz/dt), named wt_<kind>_<name>."""
    def fast(xs: ca.MX, ps: ca.MX) -> ca.MX:
        return fq(xs, ps)[:NX]
    X = ca.MX.sym("x", NX)
    Pm = ca.MX.sym("p", P.size)
    h = ca.MX.sym("h")
    k1, G, AUXm = full(X, Pm)
    k2 = fast(X + h / 2 * k1, Pm)
    k3 = fast(X + h / 2 * k2, Pm)
    k4 = fast(X + h * k3, Pm)
    xn = X + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function(f"wt_step_{name}", [X, Pm, h], [xn, G, AUXm],
                       ["x", "p", "h"], ["x_next", "guards", "aux"])
    # event location: a step of h and the guards (and aux) at its end
    Gn, AUXn = full(xn, Pm)[1:]
    probe = ca.Function(f"wt_probe_{name}", [X, Pm, h], [xn, Gn, AUXn],
                        ["x", "p", "h"], ["x_next", "guards", "aux"])
    # MULTI steps per call: fewer crossings from Python into C
    xs, gs, auxs = [], [], []
    xi = X
    for _ in range(MULTI):
        xi, gi, ai = step(xi, Pm, h)
        xs.append(xi)
        gs.append(gi)
        auxs.append(ai)
    multi = ca.Function(f"wt_multi_{name}", [X, Pm, h],
                        [ca.horzcat(*xs), ca.horzcat(*gs), ca.horzcat(*auxs)],
                        ["x", "p", "h"], ["x_next", "guards", "aux"])
    return step, multi, probe


def embedded_step(pair: EmbeddedPair, name: str, fq: ca.Function, full: ca.Function) -> ca.Function:
    """One step of the embedded FSAL pair `pair` (s stages) of the vector z
    (NZ,) = (x, work integrals), the function wt_<pair.kernel>_<name>:
    inputs z, k1 (dz/dt at z: FSAL), p, h; outputs z_next (the order-p
    solution), error (h times the error weights' sum, `EmbeddedPair.e`),
    k<s> (dz/dt at z_next, from the full evaluation `full` that also gives
    the guards and aux there), stages K (NZ, s: the dense output's), guards
    and aux at z_next. The inner stages are `fq`'s; zero coefficients are
    left out of the sums."""
    a, b, e = tuple(_floats(row) for row in pair.a), _floats(pair.b), _floats(pair.e)
    s = pair.stages
    Z = ca.MX.sym("z", NZ)
    K1 = ca.MX.sym("k1", NZ)
    Pm = ca.MX.sym("p", P.size)
    h = ca.MX.sym("h")
    ks = [K1]
    for i in range(1, s - 1):
        zi = Z + h * sum(a[i][j] * ks[j] for j in range(i) if a[i][j] != 0.0)
        ks.append(fq(zi[:NX], Pm))
    zn = Z + h * sum(b[j] * ks[j] for j in range(s - 1) if b[j] != 0.0)
    xdot_s, g_s, aux_s = full(zn[:NX], Pm)
    k_s = ca.vertcat(xdot_s, work_rates(aux_s))
    ks.append(k_s)
    err = h * sum(e[j] * ks[j] for j in range(s) if e[j] != 0.0)
    return ca.Function(f"wt_{pair.kernel}_{name}", [Z, K1, Pm, h], [zn, err, k_s, ca.horzcat(*ks), g_s, aux_s],
                       ["z", "k1", "p", "h"], ["z_next", "error", f"k{s}", "stages", "guards", "aux"])


def dormand_prince(name: str, fq: ca.Function, full: ca.Function) -> ca.Function:
    """One Dormand-Prince 5(4) step (`embedded_step` of `DORMAND_PRINCE`):
    FSAL, k7 = dz/dt at the new z; the stages K (NZ, 7) feed the dense
    output (driver.c's P_DENSE); `walktune/codegen/driver.c` drives it."""
    return embedded_step(DORMAND_PRINCE, name, fq, full)


def bogacki_shampine(name: str, fq: ca.Function, full: ca.Function) -> ca.Function:
    """One Bogacki-Shampine 3(2) step (`embedded_step` of `BOGACKI_SHAMPINE`),
    the held flow's step between the sampled controller's instants (the
    'held' libraries; driver_hold.c drives it): FSAL, k4 = dz/dt at the new
    z; the stages K (NZ, 4) feed its cubic Hermite dense output."""
    return embedded_step(BOGACKI_SHAMPINE, name, fq, full)
