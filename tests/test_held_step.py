"""The held flow's step between the sampled controller's instants (the 'held' libraries' wt_bs kernel,
Bogacki-Shampine 3(2), driven by driver_hold.c): checked against scipy's DOP853 at 1e-13 on the same
library's flow (wt_fq) over a 1 ms hold from a walking state, at its order (3, local error O(h^4)), its
embedded 2nd-order error estimate (recomputed from the stages with the pair's other weights), its FSAL
stage, and in the driver: 100 holds at the default tolerances against the same holds integrated to 1e-11."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import walktune as wt
from walktune.codegen.integrator import NZ
from walktune.config import resolve_gains_path
from walktune.plant.layout import AUX, GUARDS, NX, P
from walktune.plant.mode import Mode
from walktune.robot import Sampling, load_robot
from walktune.sim.flow import Flow
from walktune.sim.kernels import Kernels
from walktune.sim.sampled import HOLD_TOLERANCE, samp_vector

HOLD = 1e-3  # s: a hold at 1 kHz
OPT = wt.SimOptions()
#: Bogacki & Shampine's 2nd-order weights (the embedded pair's b_hat), from their paper, not the module
B_HAT = np.array([7 / 24, 1 / 4, 1 / 3, 1 / 8])


@pytest.fixture(scope="module")
def walking(biped):
    """(robot, flow with the torques the controller held there, its mode, z (NZ)): robot_v0.81 under human_scale at
    1 kHz from fig4 (it walks there, docs/robot.md), at its sample nearest 0.5 s (mid-stride), the flow set
    to the contact set held there."""
    robot = dataclasses.replace(load_robot("human_scale"), sampling=Sampling(rate=1000.0))
    gains = wt.Gains.from_yaml(resolve_gains_path("robot_v0.81"))
    r = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=0.6, robot=robot)
    i = int(np.argmin(np.abs(r.t - 0.5)))
    x = np.r_[r.q[i], r.qdot[i]]
    flow = Flow(biped, gains, actuation="joints", slope=0.0, baumgarte=OPT.baumgarte, h_min=OPT.h_min,
                blend_states=OPT.blend_states, err=None, sliding=OPT.sliding, actuators=robot.kernel_entries(),
                sampled=True)
    mode = Mode(int(r.active[i]))
    flow.set_mode(mode, x)
    flow.p[P.slice("u_hold")] = r.u[i]
    assert np.abs(r.u[i]).max() > 10.0  # N m: a stance's torques
    return robot, flow, mode, np.r_[x, np.zeros(NZ - NX)]


@pytest.fixture(scope="module")
def kernels(biped):
    """(bs, fq) of the generic 'held' library, as compiled."""
    ks = Kernels.for_biped(biped)
    ks.ensure(["held"])
    so = str(ks.paths["held"])
    return ca.external("wt_bs_held", so), ca.external("wt_fq_held", so)


def _reference(fq, z, p, h):
    """z after h under the held flow: DOP853 at rtol 1e-13 on the library's own dz/dt."""
    sol = solve_ivp(lambda _t, y: np.asarray(fq(y[:NX], p)).ravel(), (0.0, h), z, method="DOP853", rtol=1e-13,
                    atol=1e-14)
    assert sol.success
    return sol.y[:, -1]


def _norm(e, z, zn):
    """The driver's error norm over x (driver_hold.c, WT_DRIVE: atol on q, atol_rate on qdot, rtol)."""
    scale = OPT.atol + OPT.rtol * np.maximum(abs(z[:NX]), abs(zn[:NX]))  # (atol_rate: atol, the default)
    return float(np.sqrt(np.mean((e[:NX] / scale) ** 2)))


def _step(bs, fq, z, p, h):
    k1 = np.asarray(fq(z[:NX], p)).ravel()
    zn, err, k4, K, g, aux = (np.asarray(v) for v in bs(z, k1, p, h))
    return zn.ravel(), err.ravel(), k4.ravel(), K, k1


def test_a_hold_is_within_the_tolerance(walking, kernels):
    """The step of a whole 1 ms hold: accepted by its estimate, and its error against DOP853 within the
    tolerance the driver asks (the norm of driver_hold.c)."""
    _, flow, _, z = walking
    bs, fq = kernels
    zn, err, _, _, _ = _step(bs, fq, z, flow.p, HOLD)
    true = _reference(fq, z, flow.p, HOLD)
    actual = _norm(zn - true, z, zn)
    assert _norm(err, z, zn) <= 1.0  # accepted
    assert 0.0 < actual < 1.0
    assert np.abs(zn - z).max() > 1e-3  # it moved (a walking state)


def test_the_held_step_is_third_order(walking, kernels):
    """Local error O(h^4) (ratios near 16 per halving); its error estimate at least O(h^3) (the error of the
    2nd-order pair: 8 or more per halving)."""
    _, flow, _, z = walking
    bs, fq = kernels
    local, est = [], []
    for h in (HOLD, HOLD / 2, HOLD / 4):
        zn, err, _, _, _ = _step(bs, fq, z, flow.p, h)
        local.append(np.abs(zn - _reference(fq, z, flow.p, h))[:NX].max())
        est.append(np.abs(err[:NX]).max())
    for a, b in zip(local, local[1:]):
        assert 3.5 < np.log2(a / b) < 4.5
    for a, b in zip(est, est[1:]):
        assert np.log2(a / b) > 2.5


def test_the_estimate_is_the_embedded_pairs_difference_and_the_last_stage_is_fsal(walking, kernels):
    _, flow, _, z = walking
    bs, fq = kernels
    zn, err, k4, K, k1 = _step(bs, fq, z, flow.p, HOLD)
    assert K.shape == (NZ, 4)
    assert np.array_equal(K[:, 0], k1) and np.array_equal(K[:, 3], k4)
    second = z + HOLD * K @ B_HAT  # the 2nd-order solution of the same stages
    scale = np.abs(err).max()
    assert np.abs((zn - second) - err).max() < 1e-9 * scale + 1e-15
    fresh = np.asarray(fq(zn[:NX], flow.p)).ravel()  # dz/dt at the new z: the next step's first stage
    assert np.abs(fresh - k4).max() < 1e-12 * np.abs(k4).max()


def test_the_driver_holds_match_the_held_flow_integrated_to_1e_11(biped, walking):
    """100 holds of the sampled driver from the walking state (no guard armed: no event), the default
    tolerances against rtol 1e-11: one step per hold at the defaults, the same samples, and the states
    within the held flow's tolerance (rtol 1e-5, atol 1e-6 times HOLD_TOLERANCE) over the 0.1 s."""
    robot, flow, mode, z0 = walking
    driver = Kernels.for_biped(biped).driver("held")

    def holds(rtol, atol):
        ws = driver.workspace()
        io = ws.io
        io.rtol, io.atol, io.hmax, io.hmin, io.vmax, io.wtol, io.atol_rate = rtol, atol, OPT.hmax, 1e-12, 1e3, \
            0.0, atol
        io.dt, io.multi, io.has_prev = 0.0, 0, 0
        io.t, io.h, io.t_stop, io.nmax, io.fresh, io.record_start = 0.0, HOLD, 0.1, 4000, 1, 1
        io.act = mode.act
        z, p = z0.copy(), flow.p.copy()
        thr, armed = np.zeros(GUARDS.size), np.zeros(GUARDS.size)
        T, Z, A = np.zeros(4000), np.zeros((4000, NZ)), np.zeros((4000, AUX.size))
        code = ws.run_sampled(z, p, thr, armed, T, Z, A, 0, samp_vector(robot, 3))
        assert int(code) == 0
        return T[:io.n].copy(), Z[:io.n].copy(), io.accepted, io.rejected

    T, Z, accepted, rejected = holds(OPT.rtol, OPT.atol)
    Tr, Zr, accepted_r, _ = holds(1e-11, 1e-12)
    assert accepted == 100 and rejected == 0 and accepted_r > 5 * accepted  # the tight run subdivides
    on = np.isin(Tr, T)
    assert on.sum() == len(T)  # every sample instant is a step end of both
    dev = np.abs(Zr[on][:, :NX] - Z[:, :NX])
    assert dev.max() > 0
    assert (dev / (HOLD_TOLERANCE * (OPT.atol + OPT.rtol * np.abs(Zr[on][:, :NX])))).max() < 1.0
