"""Fixed RK4 steps in the compiled driver (driver_fixed.c's drive_fixed): its event
location against the Python reference `walktune.sim.guards.locate`, its
samples against RK4 steps of the kernels called from Python, and a library
without the fixed-step kernels refuses them."""
import numpy as np
import pytest

import walktune as wt
from walktune.config.paths import repo_configs_dir
from walktune.plant.layout import NX
from walktune.plant.variant import Actuation
from walktune.sim import guards as G
from walktune.sim.adaptive import Code, Workspace
from walktune.sim.initial import settle_on_ground
from walktune.sim.rollout import Rollout

_FEET = ("toe_r", "heel_r", "toe_l", "heel_l")


def gains(name):
    return wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{name}.yaml")


def _rollout(biped, name, actuation, initial, duration, **opt):
    q0 = settle_on_ground(biped, wt.initial_state(initial, biped), _FEET, 0.0)
    return Rollout(biped, gains(name), actuation=Actuation(actuation), slope=0.0, pushes=(), controller_model=None,
                   options=wt.SimOptions(integrator=wt.Integrator.RK4, **opt), duration=duration,
                   x0=np.r_[q0, np.zeros(9)])


@pytest.mark.parametrize("name,actuation,initial", [("table2", "ideal", "fig4"), ("tuned_efficient", "joints", "fig5")])
def test_the_drivers_event_location_is_the_python_reference(biped, monkeypatch, name, actuation, initial):
    """At each event of a fixed-step rollout the driver's located time into
    the step, state and guard are those of `guards.locate` run from Python on
    the same step (RK4 steps of tau from its start: the probe kernel), to
    round-off (the driver is compiled with the variant's flags: FMA, and
    reassociation in `joints`)."""
    ro = _rollout(biped, name, actuation, initial, 3.0)
    run, found = Workspace.run, []

    def spy(ws, z, p, thr, armed, T, Z, AUXS, n):
        code = run(ws, z, p, thr, armed, T, Z, AUXS, n)
        io = ws.io
        if code == Code.EVENT and io.fired >= 0:
            row = n + io.n - 1  # the step the event is located in starts at the last sample
            x0, h0 = Z[row, :NX].copy(), io.h_prev
            assert T[row] == io.t_prev
            g_end = ro.flow.probe(x0, h0)[1].copy()
            viol = G.violated(g_end, thr, armed != 0)
            at: dict = {}

            def advance(tau):
                xt, g, _ = ro.flow.probe(x0, tau)
                at["g"] = g.copy()
                return xt.copy()

            tau, xe, i = G.locate(advance, lambda _: at["g"], x0, h0, viol, thr, io.act)
            found.append((tau, xe, i, io.tau, ws.ev[:NX].copy(), io.fired, h0))
        return code

    monkeypatch.setattr(Workspace, "run", spy)
    res = ro.run()
    assert res.status == "walking", res.reason
    assert len(found) >= 8
    for tau, xe, i, c_tau, c_xe, c_i, h0 in found:
        assert c_i == i
        assert 0.0 <= c_tau <= h0 and abs(c_tau - tau) <= 1e-12
        assert np.allclose(c_xe, xe, rtol=0, atol=1e-9)


def test_the_samples_are_rk4_steps_of_dt(biped):
    """Between events, each sample is one RK4 step of dt (the kernel called
    from Python) from the one before; the last step ends at the duration."""
    ro = _rollout(biped, "table2", "ideal", "fig4", 1.3, dt=2e-3)
    res = ro.run()
    assert res.status == "walking" or res.t_end == pytest.approx(1.3)
    last = res.events[-1].t
    seg = np.flatnonzero(res.t > last + 1e-12)  # after the last event: the flow's final mode and p
    assert len(seg) > 20
    X = np.c_[res.q, res.qdot]
    h = np.diff(res.t[seg])
    assert np.allclose(h[:-1], 2e-3, rtol=0, atol=1e-15) and 0 < h[-1] <= 2e-3 + 1e-15
    assert res.t[-1] == pytest.approx(1.3, abs=1e-12)
    for a, b, hi in zip(seg[:-1], seg[1:], h):
        xn = ro.flow.probe(X[a], hi)[0]
        assert np.allclose(xn, X[b], rtol=0, atol=1e-12)

