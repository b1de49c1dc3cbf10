"""The integrators' numerics built from the plant's flow: RK4 and
Dormand-Prince 5(4) steps as CasADi functions (compiled into each library).

The stage functions (`eval`: xdot, guards, aux; `fq`: dz/dt of z = (x, work
integrals)) stay SX; the steps compose them in MX. The fixed-step RK4
`step`, `probe` (a step, then the guards and aux at its end: event
location) and `multi` (`MULTI` steps per call); the adaptive `dp` step
(`walktune/codegen/driver.c` drives it); the sampled controller's `bs` step of
the held flow (Bogacki-Shampine 3(2): `walktune/codegen/driver_hold.c`).
"""
from __future__ import annotations

import casadi as ca

from walktune.plant.aux import NQ, work_rates
from walktune.plant.layout import NX, P

__all__ = ["BS_A", "BS_B", "BS_C", "BS_E", "DP_A", "DP_B", "DP_C", "DP_E", "MULTI", "NZ", "bogacki_shampine",
           "dormand_prince", "rk4"]

NZ = NX + NQ
#: RK4 steps per call of the `multi` kernels; column k of their outputs is
#: (state after step k+1, guards and aux at the state before it). The
#: driver's fixed steps keep their rule: runs of MULTI whole steps of dt
#: where every guard is armed (driver_fixed.c's io.multi, `SimOptions.multi_step`;
#: the kernel itself no longer runs)
MULTI = 16
#: Dormand-Prince 5(4) (Dormand & Prince 1980; the coefficients of Hairer,
#: Norsett & Wanner, Table II.5.2): stage matrix, 5th-order weights, error
#: weights (b - b_hat, with the FSAL stage k7)
DP_C = (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0, 1.0)
DP_A = ((), (1 / 5,), (3 / 40, 9 / 40), (44 / 45, -56 / 15, 32 / 9),
        (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
        (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656))
DP_B = (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84)
DP_E = (-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40)
#: Bogacki-Shampine 3(2) (Bogacki & Shampine 1989; scipy's RK23): stage
#: matrix, 3rd-order weights (the FSAL stage k4 is dz/dt at the new z) and
#: error weights (b - b_hat, the 2nd-order pair's b_hat = 7/24, 1/4, 1/3, 1/8)
BS_C = (0.0, 1 / 2, 3 / 4, 1.0)
BS_A = ((), (1 / 2,), (0.0, 3 / 4))
BS_B = (2 / 9, 1 / 3, 4 / 9)
BS_E = (-5 / 72, 1 / 12, 1 / 9, -1 / 8)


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


def dormand_prince(name: str, fq: ca.Function, full: ca.Function) -> ca.Function:
    """One Dormand-Prince 5(4) step of the vector z (NZ,) = (x, work
    integrals) (FSAL: k1 is an input, k7 = dz/dt at the new z, from the
    full evaluation that also gives the guards and aux there); the
    stages K (NZ, 7) feed the dense output (`DP_DENSE`)."""
    Z = ca.MX.sym("z", NZ)
    K1 = ca.MX.sym("k1", NZ)
    Pm = ca.MX.sym("p", P.size)
    h = ca.MX.sym("h")
    ks = [K1]
    for i in range(1, 6):
        zi = Z + h * sum(DP_A[i][j] * ks[j] for j in range(i) if DP_A[i][j] != 0.0)
        ks.append(fq(zi[:NX], Pm))
    zn = Z + h * sum(DP_B[j] * ks[j] for j in range(6) if DP_B[j] != 0.0)
    xdot7, g7, aux7 = full(zn[:NX], Pm)
    k7 = ca.vertcat(xdot7, work_rates(aux7))
    ks.append(k7)
    err = h * sum(DP_E[j] * ks[j] for j in range(7) if DP_E[j] != 0.0)
    return ca.Function(f"wt_dp_{name}", [Z, K1, Pm, h], [zn, err, k7, ca.horzcat(*ks), g7, aux7],
                       ["z", "k1", "p", "h"], ["z_next", "error", "k7", "stages", "guards", "aux"])


def bogacki_shampine(name: str, fq: ca.Function, full: ca.Function) -> ca.Function:
    """One Bogacki-Shampine 3(2) step of z (NZ,) = (x, work integrals), the
    held flow's step between the sampled controller's instants (the 'held'
    libraries; driver_hold.c drives it): as `dormand_prince`'s outputs (FSAL:
    k1 an input, k4 = dz/dt at the new z from the full evaluation that also
    gives the guards and aux there), with 4 stages instead of 7; the stages
    K (NZ, 4) feed its cubic Hermite dense output."""
    Z = ca.MX.sym("z", NZ)
    K1 = ca.MX.sym("k1", NZ)
    Pm = ca.MX.sym("p", P.size)
    h = ca.MX.sym("h")
    ks = [K1]
    for i in range(1, 3):
        zi = Z + h * sum(BS_A[i][j] * ks[j] for j in range(i) if BS_A[i][j] != 0.0)
        ks.append(fq(zi[:NX], Pm))
    zn = Z + h * sum(BS_B[j] * ks[j] for j in range(3))
    xdot4, g4, aux4 = full(zn[:NX], Pm)
    k4 = ca.vertcat(xdot4, work_rates(aux4))
    ks.append(k4)
    err = h * sum(BS_E[j] * ks[j] for j in range(4))
    return ca.Function(f"wt_bs_{name}", [Z, K1, Pm, h], [zn, err, k4, ca.horzcat(*ks), g4, aux4],
                       ["z", "k1", "p", "h"], ["z_next", "error", "k4", "stages", "guards", "aux"])
