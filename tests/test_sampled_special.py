"""The sampled controller's driver on a 'held' library specialized to the plant's contact mode
(`walktune.codegen.functions`: its eval, fq and dp with the mode's flags as constants, its controller kernel
ctrl generic; `walktune.sim.flow.Flow` runs it between the samples): checked against the generic 'held'
library, the same samples, seed and sensed contact sets, over a tenth of a second of holds."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

import walktune as wt
from walktune.codegen.build import compile_special
from walktune.codegen.integrator import NZ
from walktune.codegen.names import special_name
from walktune.config.paths import repo_configs_dir
from walktune.plant.layout import AUX, GUARDS, NX, P
from walktune.plant.mode import FLAGS, Mode
from walktune.robot import Sampling, load_robot
from walktune.sim.flow import Flow
from walktune.sim.kernels import Kernels
from walktune.sim.sampled import SAMP, samp_vector

HOLDS = 100  # 1 ms holds: 0.1 s
#: the tests on a specialized library: it compiles in 10-30 s (the fixture's, once, by the load)
on_library = pytest.mark.slow


@pytest.fixture(scope="module")
def standing(biped):
    """(robot, flow, x, mode): human_scale sampled at 1 kHz, which stands on one foot after 0.86 s
    (docs/robot.md), at its state at 1 s, the flow set to the mode it holds there."""
    robot = dataclasses.replace(load_robot("human_scale"), sampling=Sampling(rate=1000.0))
    gains = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")
    r = wt.simulate(biped, gains, wt.initial_state("fig5", biped), duration=1.0, robot=robot)
    x = np.r_[r.q[-1], r.qdot[-1]]
    opt = wt.SimOptions()
    flow = Flow(biped, gains, actuation="joints", slope=0.0, baumgarte=opt.baumgarte, h_min=opt.h_min,
                blend_states=opt.blend_states, err=None, sliding=opt.sliding, actuators=robot.kernel_entries(),
                sampled=True)
    mode = Mode(int(r.active[-1]), 0, 0b00)
    assert mode.act & 0b0011 == 0b0011  # the right foot flat on the ground
    flow.set_mode(mode, x)
    return robot, flow, x, mode


@pytest.fixture(scope="module")
def special(biped, standing, tmp_path_factory):
    """(library, flags) of 'held' specialized to the standing mode (compiled as the background compiler does)."""
    flags = standing[1].p[FLAGS].copy()
    so = tmp_path_factory.mktemp("held") / "special.so"
    compile_special(biped, "held", flags, so)
    return so, flags


def _holds(driver, robot, flow, x, mode, seed):
    """HOLDS sample periods of the sampled driver from x in mode (no guard armed: no event): the samples,
    the held torques at the end, samp and the step counts."""
    ws = driver.workspace()
    io = ws.io
    opt = wt.SimOptions()
    io.rtol, io.atol, io.hmax, io.hmin, io.vmax, io.wtol, io.atol_rate = (opt.rtol, opt.atol, opt.hmax, 1e-10,
                                                                          1e3, opt.wtol, opt.atol)
    io.dt, io.multi, io.has_prev = 0.0, 0, 0
    io.t, io.h, io.t_stop, io.nmax, io.fresh, io.record_start, io.act = 0.0, 1e-3, HOLDS / 1000.0, 4 * HOLDS, 1, 1, \
        mode.act
    z, p, samp = np.r_[x, np.zeros(NZ - NX)], flow.p.copy(), samp_vector(robot, seed)
    thr, armed = np.zeros(GUARDS.size), np.zeros(GUARDS.size)
    T, Z, AUXS = np.zeros(4 * HOLDS), np.zeros((4 * HOLDS, NZ)), np.zeros((4 * HOLDS, AUX.size))
    code = ws.run_sampled(z, p, thr, armed, T, Z, AUXS, 0, samp)
    return int(code), T[:io.n].copy(), Z[:io.n].copy(), P.get(p, "u_hold").copy(), samp, io.accepted, io.rejected


@on_library
def test_a_mode_specialized_held_library_drives_the_generic_sampled_run(biped, standing, special):
    """Same samples, seed and sensed sets; the states and held torques to round-off (1e-12 relative)."""
    robot, flow, x, mode = standing
    so, flags = special
    ks = Kernels.for_biped(biped)
    generic = _holds(ks.driver("held"), robot, flow, x, mode, seed=11)
    spec = _holds(ks._special_driver(so, "held", flags), robot, flow, x, mode, seed=11)
    code, T, Z, u, samp, accepted, rejected = generic
    assert code == spec[0] == 0 and accepted == spec[5] >= HOLDS and rejected == spec[6]  # one step per hold at least
    assert np.array_equal(T, spec[1])  # the same step ends: the sample instants
    scale = np.maximum(1.0, np.abs(Z).max(axis=0))
    assert np.abs(spec[2] - Z).max(axis=0).max() > 0  # a different library, not the same one twice
    assert (np.abs(spec[2] - Z) / scale).max() < 1e-12
    assert np.abs(spec[3] - u).max() < 1e-12 * max(1.0, np.abs(u).max())
    assert np.abs(u).max() > 1.0  # torques were applied (N m)
    rng = SAMP.index("rng")
    assert samp[SAMP.index("k")] == spec[4][SAMP.index("k")] == HOLDS  # the samples taken (t = 0 .. 99 ms)
    assert samp[rng:rng + 1].view(np.uint64)[0] == spec[4][rng:rng + 1].view(np.uint64)[0]  # the same draws
    assert samp[SAMP.index("sensed")] == spec[4][SAMP.index("sensed")]


@on_library
def test_the_specialized_library_holds_the_mode_as_constants_and_switches_its_controller(biped, standing, special):
    """Its flow ignores p's flags (the mode's are constants). Its controller kernel reads p's act (the sensed
    contact set): for the mode's set and the mode's less one constraint (the release tests) its terms with
    that set as constants, the generic kernel's to round-off; for any other set the generic kernel itself."""
    _, flow, x, mode = standing
    so, flags = special
    name = special_name("held", flags)
    ks = Kernels.for_biped(biped)
    other = flow.p.copy()
    other[FLAGS] = Mode(0b0100, 0, 0b11).flags()  # another mode in p: the toe of the left foot only
    spec_eval = ca.external(f"wt_eval_{name}", str(so))
    gen = [np.asarray(v).ravel() for v in ks.function("eval", "held").call([x, flow.p])]
    for a, b in zip(gen, (np.asarray(v).ravel() for v in spec_eval.call([x, other]))):
        assert np.allclose(a, b, rtol=1e-9, atol=1e-9)
    spec_ctrl = ca.external(f"wt_ctrl_{name}", str(so))
    ks.ensure(("held",))
    gen_ctrl = ca.external("wt_ctrl_held", str(ks.paths["held"]))
    act = P.slice("act")
    us = {}
    for sensed in range(64):
        ps = flow.p.copy()
        ps[act] = [sensed >> i & 1 for i in range(6)]
        g = [np.asarray(v).ravel() for v in gen_ctrl.call([x, ps])]
        s = [np.asarray(v).ravel() for v in spec_ctrl.call([x, ps])]
        us[sensed] = g[0]
        if sensed == mode.act or (sensed | mode.act == mode.act and bin(mode.act ^ sensed).count("1") == 1):
            for a, b in zip(g, s):
                assert np.abs(a - b).max() <= 1e-11 * max(1.0, np.abs(a).max())
            assert any(not np.array_equal(a, b) for a, b in zip(g, s))  # computed otherwise (constants folded)
        else:
            assert all(np.array_equal(a, b) for a, b in zip(g, s)), sensed
    assert np.abs(us[mode.act] - us[0b0100]).max() > 1e-3  # the sensed set matters to the controller's u (N m)


@on_library
def test_the_sampled_flow_runs_the_specialized_library_of_its_mode(biped, standing, special):
    """`Flow.driver` of a sampled flow: the mode's specialized 'held' driver when this process has it."""
    _, flow, x, mode = standing
    so, flags = special
    ks = Kernels.for_biped(biped)
    key = ("held", flags.tobytes())
    saved = ks._special.get(key)
    drv = ks._special_driver(so, "held", flags)
    try:
        ks._special[key] = (so, drv)
        flow._drivers.clear()
        flow._current.clear()
        assert flow.driver() is drv and drv.sampled_fn is not None
    finally:
        if saved is None:
            ks._special.pop(key, None)
        else:
            ks._special[key] = saved
        flow._drivers.clear()
        flow._current.clear()


def test_the_sensed_sets_of_a_mode_are_its_set_and_its_set_less_one_constraint():
    """`_sensed_sets` against every subset of the six constraints (brute force): the mode's act first,
    then each subset that lacks exactly one of act's constraints."""
    from walktune.codegen.functions import _sensed_sets

    for act in range(64):
        sets = _sensed_sets(Mode(act, 0, 0b01).flags())
        assert sets[0] == act and len(set(sets)) == len(sets)
        assert set(sets[1:]) == {s for s in range(64) if s | act == act and bin(act ^ s).count("1") == 1}


def test_held_libraries_and_only_they_are_compiled_with_the_sampled_controller(tmp_path):
    """The compiler's sources: -DWT_HELD for 'held' and its mode-specialized names, for no other library."""
    from walktune.codegen.background import sources
    from walktune.plant.variant import VARIANTS

    src = tmp_path / "k.c"
    flags = Mode(0b010111, 0, 0b00).flags()
    for variant in VARIANTS:
        for name in (variant, special_name(variant, flags)):
            assert ("-DWT_HELD" in sources(src, name)) == (variant == "held"), name
