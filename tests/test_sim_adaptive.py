"""The adaptive integrator (Dormand-Prince 5(4) in compiled C, walktune.sim.adaptive):
its tables against scipy's, its events, its
work integrals and its accuracy against fine fixed RK4 steps."""
import re
from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate._ivp.rk import RK45

import walktune as wt
from walktune.config.paths import repo_configs_dir
from walktune.model.symbolic import POINTS
from walktune.codegen import integrator as I
from walktune.codegen.build import compile_special
from walktune.codegen.names import special_name
from walktune.codegen.toolchain import DRIVER_SOURCES
from walktune.sim import kernels as K


def gains(name):
    return wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{name}.yaml")


def _c_number(expr: str) -> float:
    """A C constant expression 'a / b' or 'a' of driver.c."""
    parts = [p.strip().rstrip("0").rstrip(".") or "0" for p in expr.split("/")]
    v = Fraction(parts[0])
    for p in parts[1:]:
        v /= Fraction(p)
    return float(v)


def test_the_tables_are_dormand_prince_as_scipy_has_them():
    A = np.zeros((6, 5))
    for i, row in enumerate(I.DP_A):
        A[i, :len(row)] = row
    assert np.allclose(A, RK45.A, rtol=1e-15, atol=0)
    assert np.allclose(I.DP_B, RK45.B, rtol=1e-15, atol=0)
    assert np.allclose(I.DP_E, RK45.E, rtol=1e-15, atol=0)
    assert np.allclose(I.DP_C[:6], RK45.C, rtol=1e-15, atol=0)
    src = "\n".join(piece.read_text() for piece in DRIVER_SOURCES)  # the table sits in one of driver.c's pieces
    found = re.search(r"P_DENSE\[NSTAGE\]\[4\] = \{(.*?)\};", src, re.DOTALL)
    assert found, "P_DENSE not found in the driver's sources"
    block = found.group(1)
    rows = re.findall(r"\{([^{}]*)\}", block)
    P = np.array([[_c_number(c) for c in r.split(",")] for r in rows])
    assert P.shape == (7, 4) and np.allclose(P, RK45.P, rtol=1e-15, atol=0)


@pytest.fixture(scope="module")
def pair(biped):
    """3 s of Table II from fig4 in `ideal`: the adaptive default and RK4 at 0.25 ms."""
    q0 = wt.initial_state("fig4", biped)
    a = wt.simulate(biped, gains("table2"), q0, duration=3.0, actuation="ideal")
    b = wt.simulate(biped, gains("table2"), q0, duration=3.0, actuation="ideal", dt=2.5e-4)
    return a, b


def test_adaptive_steps_follow_fine_fixed_steps(pair):
    a, b = pair
    assert a.metrics["dt"] > 2e-3          # long steps: the point of it
    assert [e.kind for e in a.events] == [e.kind for e in b.events]
    ta, tb = np.array([e.t for e in a.events]), np.array([e.t for e in b.events])
    assert np.abs(ta - tb).max() < 1e-5    # s
    assert np.abs(a.q[-1] - b.q[-1]).max() < 1e-4


def test_arrivals_are_located_on_the_surface(biped, pair):
    """The event state lies on the guard's surface: the landing point's gap is
    within the gap threshold (1e-9 m) of zero, on the free side."""
    a, _ = pair
    n = 0
    for e in a.events:
        if e.kind in ("strike", "touchdown"):
            gaps = biped.gaps(e.q)
            for name in e.detail.split(","):
                if name in POINTS:
                    assert -2e-9 <= gaps[POINTS.index(name)] < 1e-8, (e, gaps)
                    n += 1
    assert n >= 5


def test_the_work_integrals_match_the_trapezoid_of_fine_samples(pair):
    """The costs of transport from the quadrature states against the
    trapezoid of the powers sampled every 0.25 ms (RK4). Measured: within 3.6e-5 of each other for
    every key, and the same at 0.5 ms and 0.125 ms (so it is the adaptive run's own error, not the
    trapezoid's); 2e-4 leaves a factor 5 (it was 2e-3, 60 times the measured difference)."""
    a, b = pair
    for key in ("cot_positive", "cot_absolute", "cot_elements"):
        assert a.metrics[key] == pytest.approx(b.metrics[key], rel=2e-4), key


def test_tightening_the_tolerance_converges(biped):
    q0 = wt.initial_state("fig4", biped)
    runs = [wt.simulate(biped, gains("tuned_efficient"), q0, duration=1.0, actuation="joints",
                        options=wt.SimOptions(rtol=r, atol=r / 10)) for r in (1e-5, 1e-6, 1e-8)]
    e1 = np.abs(runs[0].q[-1] - runs[2].q[-1]).max()
    e2 = np.abs(runs[1].q[-1] - runs[2].q[-1]).max()
    assert e1 < 1e-4 and e2 < e1
    assert len(runs[0].t) < len(runs[1].t) < len(runs[2].t)


def test_bad_integrator_is_refused():
    with pytest.raises(TypeError, match="integrator must be Integrator.DP5 or Integrator.RK4"):
        wt.SimOptions(integrator="euler")


def test_refresh_switches_to_a_library_that_appeared(biped, tmp_path):
    """A process on -O0 kernels switches between runs once the optimized
    library exists (`Kernels.refresh_all`, called by the tuning worker)."""
    import shutil

    ks = K.Kernels(biped)
    ks.ensure(("ideal",))
    so = ks.paths["ideal"]
    opt = tmp_path / so.name
    ks.pending["ideal"] = opt           # as if the optimized one were still compiling
    loaded = K.Kernels._loaded
    K.Kernels._loaded = {"test-refresh": ks}  # this one alone (others may switch too on a new cache)
    try:
        assert "ideal" not in K.Kernels.refresh_all() and ks.paths["ideal"] == so
        shutil.copy(so, opt)
        assert "ideal" not in K.Kernels.refresh_all()  # unsealed: not loaded
        assert not opt.exists()  # and removed
        shutil.copy(so, opt)
        shutil.copy(so.with_name(so.name + ".json"), opt.with_name(opt.name + ".json"))  # sealed
        assert "ideal" in K.Kernels.refresh_all()
        assert ks.paths["ideal"] == opt and not ks.pending
        assert ks.driver("ideal") is ks.driver("ideal")
        assert opt in ks._drivers
    finally:
        K.Kernels._loaded = loaded


def test_mode_specialized_kernels_compute_the_generic_flow(biped, tmp_path):
    """A contact mode's kernels with its flags as constants (compiled as the
    background compiler does) give the generic kernels' xdot, guards, aux and
    one Dormand-Prince step, to round-off."""
    import casadi as ca

    from walktune.sim.flow import Flow
    from walktune.plant.mode import Mode

    flow = Flow(biped, gains("table2"), actuation="ideal", slope=0.0, baumgarte=100.0, h_min=0.8,
                blend_states=True, err=None, sliding=wt.Sliding.QP)
    q0 = wt.initial_state("fig4", biped)
    rng = np.random.default_rng(5)
    x = np.r_[q0, 0.3 * rng.normal(size=9)]
    mode = Mode(0b100110, 0, 0b01)  # heel_r, toe_l held, left knee at its stop
    flow.set_mode(mode, x)
    flags = flow.p[:20].copy()
    so = tmp_path / "special.so"
    compile_special(biped, "ideal", flags, so)
    name = special_name("ideal", flags)
    mon = sum(int(v) << i for i, v in enumerate(mode.monitored()))
    assert name == f"ideal_a{mode.act}s{mode.slide}m{mon}f{mode.fwd}" == "ideal_a38s0m63f1"
    ks = K.Kernels.for_biped(biped)
    for kind, args in (("eval", (x, flow.p)), ("dp", (np.r_[x, 0, 0, 0], np.zeros(21), flow.p, 2e-3))):
        gen = [np.asarray(v) for v in ks.function(kind, "ideal").call(list(args))]
        spe = [np.asarray(v) for v in ca.external(f"wt_{kind}_{name}", str(so)).call(list(args))]
        for a, b in zip(gen, spe):
            assert np.allclose(a, b, rtol=1e-9, atol=1e-9), kind
    assert ks._special_driver(so, "ideal", flags) is not None  # its driver loads


@pytest.mark.slow  # about 22 s in the full run
def test_specialized_kernels_are_queued_and_built_by_one_background_compiler(biped, tmp_path, monkeypatch):
    """Rollouts queue the modes they visit; one compiler per cache builds
    them; a later process (or refresh_all) runs on them and walks the same."""
    import subprocess
    import sys
    import time

    code = ("import sys, walktune as wt; from walktune.sim import kernels as K; b = wt.Biped.default(); "
            "r = wt.simulate(b, wt.Gains.from_yaml(sys.argv[1]), wt.initial_state('fig4', b), duration=2.0, "
            "actuation='ideal'); s = K.Kernels.for_biped(b)._special.values(); "
            "print(r.status, repr(float(r.q[-1, 0])), sum(d is not None for _, d in s), len(s))")
    env = dict(__import__("os").environ, WALKTUNE_CACHE=str(tmp_path), WALKTUNE_SPECIALIZE="1")
    cmd = [sys.executable, "-c", code, str(repo_configs_dir() / "gains" / "table2.yaml")]
    first = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, check=True)
    status, x1, used, modes = first.stdout.split()
    assert used == "0" and int(modes) >= 3
    deadline = time.time() + 600
    while (list(tmp_path.glob("special-*.job")) or list(tmp_path.glob("*.queued"))
           or list(tmp_path.glob("*.building"))) and time.time() < deadline:
        time.sleep(1.0)
    assert len(list(tmp_path.glob("special_ideal_*.so"))) == int(modes)
    later = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, check=True)
    status2, x2, used2, modes2 = later.stdout.split()
    assert status2 == status and used2 == modes2 == modes
    assert abs(float(x2) - float(x1)) < 1e-6   # round-off apart
    assert not list(tmp_path.glob("build-*"))
