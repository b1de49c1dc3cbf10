"""Friction variants' kernels specialized to one contact mode and its slip
signs (walktune.plant.friction.mode_friction_acceleration, the libraries'
names and job files of walktune.codegen).

Checked against the equations eq. (7) with friction columns solves (M qdd =
Q - h - G + B^T lambda, C qdd = b on the held rows), against the generic
friction kernels (QR on the masked 10 x 10 system), and, where no foot
slips, against the no-friction plant's own arithmetic (bit for bit).
"""
from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest
from _friction_kkt import check_eq7_with_friction_columns, kkt_case

import walktune as wt
from walktune.codegen.functions import kernel_functions, plant_of
from walktune.codegen.job_data import BadJob, params_to_data
from walktune.codegen.names import foreign, library_path, special_name
from walktune.codegen.specialize import read_job
from walktune.plant.acceleration import acceleration_function, row_flags
from walktune.plant.friction import friction_acceleration_function, mode_friction_acceleration
from walktune.plant.layout import P
from walktune.plant.mode import Mode
from walktune.plant.variant import PlantVariant
from walktune.sim.flow import Flow

SLIPS = ((0, 0), (1, 0), (-1, 0), (0, 1), (1, -1))


@pytest.fixture(scope="module")
def biped():
    return wt.Biped.default()


def _mode_function(f, slip):
    """mode_friction_acceleration as a Function of (M, hG, A, b, Q, mu) for numeric flags f and slip."""
    M, hG, A, b, Q, mu = (ca.SX.sym(n, *s) for n, s in (("M", (9, 9)), ("hG", (9, 1)), ("A", (10, 9)),
                                                         ("b", (10, 1)), ("Q", (9, 1)), ("mu", (1, 1))))
    out = mode_friction_acceleration(M=M, hG=hG, A=A, b=b, f=ca.SX(ca.DM(f)), Q=Q, mu=mu,
                                     slip=ca.SX(ca.DM(np.array(slip, float))), plain=acceleration_function())
    return ca.Function("mode", [M, hG, A, b, Q, mu], list(out))


@pytest.mark.parametrize("act", [0b0011, 0b0110, 0b1111, 0b010010, 0b110011, 0b110000, 0])
def test_the_mode_solve_meets_eq7_with_friction_columns_and_the_generic_qr(act):
    """The held-rows solve of one mode: M qdd = Q - h - G + B^T lambda and C qdd = b on the held
    rows (B: a slipping point's normal row J_n - mu s J_t), the released rows' multipliers 0, and
    d lambda / d Q against a finite difference; and the generic kernel's (QR on the masked 10 x 10
    matrix) qdd, lambda and d lambda / d Q to 1e-12 relative (also with slip signs on feet in the air:
    they change nothing)."""
    F = friction_acceleration_function()
    case = kkt_case(act)
    M, hG, A, b, Q = case
    f = np.asarray(row_flags(np.array([act >> i & 1 for i in range(6)], float))).ravel()
    mu = 0.7
    for slip in SLIPS:
        fn = _mode_function(f, slip)
        qdd, lam, dlam = (np.asarray(v) for v in fn(M, hG, A, b, Q, mu))
        qdd, lam = qdd.ravel(), lam.ravel()
        held = check_eq7_with_friction_columns(case, f, slip, mu, qdd, lam, dlam,
                                               lambda Q2, fn=fn: fn(M, hG, A, b, Q2, mu)[1])
        assert not lam[~held].any() and not dlam[~held].any()
        gen = [np.asarray(v) for v in F(M, hG, A, b, f, Q, mu, np.array(slip, float))]
        for a, s in zip(gen, (qdd, lam, dlam)):
            a = a.ravel()
            assert np.abs(a - s.ravel()).max() <= 1e-12 * np.abs(a).max(initial=0.0), slip


def _flow(biped, friction=0.8):
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path("tuned_efficient"))
    return Flow(biped, gains, actuation="joints", slope=0.0, baumgarte=100.0, h_min=0.8, blend_states=True,
                err=None, sliding=wt.Sliding.QP, friction=friction)


def _state(biped, seed=5):
    rng = np.random.default_rng(seed)
    return np.r_[wt.initial_state("fig4", biped), 0.3 * rng.normal(size=9)]


def test_without_slip_the_mode_kernel_runs_the_no_friction_plants_arithmetic(biped):
    """Where no foot slips, the friction variant's mode-specialized flow is eq. (7) of the
    no-friction plant (C M^-1 C^T by Cholesky): its xdot is the no-friction variant's
    specialized xdot bit for bit, and the generic friction kernel's (QR) to 1e-12 relative."""
    flow = _flow(biped)
    x = _state(biped)
    plant = plant_of(biped)
    for act in (0b000011, 0b001111, 0b011011):
        flow.set_mode(Mode(act, 0, 0b01), x)
        flags = flow.p[:20].copy()
        fric = kernel_functions(plant, PlantVariant.of_name("joints_fric"), flags, [0.0, 0.0])[0]
        plain = kernel_functions(plant, PlantVariant.of_name("joints"), flags)[0]
        xf = np.asarray(fric(x, flow.p)[0]).ravel()
        assert np.array_equal(xf, np.asarray(plain(x, flow.p)[0]).ravel())
        gen = np.asarray(kernel_functions(plant, PlantVariant.of_name("joints_fric"))[0](x, flow.p)[0]).ravel()
        assert np.abs(xf - gen).max() <= 1e-12 * np.abs(gen).max()


@pytest.mark.slow  # compiles one specialized library (5 to 10 s on a loaded machine)
def test_a_compiled_friction_mode_library_computes_the_generic_flow(biped, tmp_path):
    """A slipping mode's library (flags and slip signs as constants, compiled as the background
    compiler does) gives the generic friction kernels' xdot, guards, aux and one Dormand-Prince
    step to 1e-11 relative (of each output's largest entry; measured: 1.3e-12, the step's error
    estimate), and its driver loads."""
    from walktune.codegen.build import compile_special
    from walktune.sim import kernels as K

    flow = _flow(biped)
    x = _state(biped)
    mode = Mode(0b110011, 0, 0b01, (1, 0))  # both feet flat, both knees locked, the right foot slipping forward
    flow.set_mode(mode, x)
    flags, slip = flow.p[:20].copy(), flow.p[P.slice("slip")].copy()
    name = special_name("joints_fric", flags, slip)
    assert name == "joints_fric_a51s0m47f1_slipp0"
    so = tmp_path / "special.so"
    compile_special(biped, "joints_fric", flags, so, slip)
    ks = K.Kernels.for_biped(biped)
    for kind, args in (("eval", (x, flow.p)), ("dp", (np.r_[x, 0, 0, 0], np.zeros(21), flow.p, 2e-3))):
        gen = [np.asarray(v).ravel() for v in ks.function(kind, "joints_fric").call(list(args))]
        spe = [np.asarray(v).ravel() for v in ca.external(f"wt_{kind}_{name}", str(so)).call(list(args))]
        for a, s in zip(gen, spe):
            big = np.abs(a[np.abs(a) < 1e9]).max()  # (guards that do not apply are BIG)
            assert np.abs(a - s).max() <= 1e-11 * big, kind
    assert ks._special_driver(so, "joints_fric", flags, slip) is not None


def test_a_friction_mode_library_is_named_by_its_slip_signs_and_no_other_name_changes(biped):
    flags = [0.0] * 20
    flags[0] = flags[1] = 1.0
    assert special_name("ideal", flags) == "ideal_a3s0m0f0"  # the no-friction libraries' names, as before
    assert special_name("joints_ground_fric", flags, [-1.0, 0.0]) == "joints_ground_fric_a3s0m0f0_slipn0"
    assert special_name("joints_ground_fric", flags, [0, 1]) == "joints_ground_fric_a3s0m0f0_slip0p"
    names = {library_path(biped, v, name=special_name(v, flags, s)).name
             for v, s in (("ideal", None), ("joints_fric", [1, -1]), ("qp1_act_err_ground_fric", [0, 0]))}
    assert not foreign(names)  # this machine builds them
    wrong = {library_path(biped, v, name=special_name(v, flags, s)).name
             for v, s in (("ideal", [1, 0]), ("joints_fric", None))}
    assert foreign(wrong) == wrong  # slip signs on a no-friction variant, none on a friction one


def test_a_friction_variant_is_specialized_with_its_slip_signs_only(biped):
    plant = plant_of(biped)
    with pytest.raises(ValueError, match="friction variant"):
        kernel_functions(plant, PlantVariant.of_name("joints_fric"), [0.0] * 20)
    with pytest.raises(ValueError, match="friction variant"):
        kernel_functions(plant, PlantVariant.of_name("joints"), [0.0] * 20, [0.0, 0.0])


def _job(tmp_path, items):
    path = tmp_path / "special-x.job"
    path.write_text(json.dumps({"params": params_to_data(wt.Biped.default().params), "items": items}))
    return path


def test_a_job_carries_a_friction_variants_slip_signs(tmp_path):
    flags = [1, 1] + [0] * 18
    _, items = read_job(_job(tmp_path, [["ideal", flags], ["joints_ground_fric", flags, [-1, 1]]]))
    assert items == [("ideal", [float(v) for v in flags], None),
                     ("joints_ground_fric", [float(v) for v in flags], [-1.0, 1.0])]


@pytest.mark.parametrize("item", [["joints_fric", [0] * 20],               # a friction variant without its signs
                                  ["ideal", [0] * 20, [0, 0]],             # signs on a no-friction variant
                                  ["joints_fric", [0] * 20, [2, 0]],       # not -1, 0, +1
                                  ["joints_fric", [0] * 20, [True, 0]],
                                  ["joints_fric", [0] * 20, [0]],
                                  ["joints_fric", [0] * 20, "/tmp/x.so"]])
def test_a_job_with_bad_slip_signs_is_refused(tmp_path, item):
    with pytest.raises(BadJob, match=r"items\[0\]: expected \[variant, 20 flags 0/1\]"):
        read_job(_job(tmp_path, [item]))


def test_the_flow_asks_for_a_friction_modes_library_with_its_slip_signs(biped, monkeypatch):
    """The friction variants' drivers are mode-specialized too: the mode's flags and slip signs
    are asked for (each (mode, slip signs) its own library); the infinite-friction flow asks without signs."""
    asked = []
    for mu, mode in ((0.8, Mode(0b000011, 0, 0b01, (-1, 0))), (0.8, Mode(0b000011, 0, 0b01, (0, 0))),
                     (float("inf"), Mode(0b000011, 0, 0b01))):
        flow = _flow(biped, mu)
        monkeypatch.setattr(flow._ks, "special_driver",
                            lambda v, f, s=None: asked.append((v, f.copy(), None if s is None else s.tolist())))
        flow.set_mode(mode, _state(biped))
        flow.driver()
    assert [(v, s) for v, _, s in asked] == [("joints_fric", [-1.0, 0.0]), ("joints_fric", [0.0, 0.0]),
                                             ("joints", None)]
    assert all(np.array_equal(f, asked[0][1]) for _, f, _ in asked)


@pytest.mark.slow  # the background compiler builds one friction mode's library (4 to 10 s on a loaded machine)
def test_a_friction_modes_library_is_requested_built_in_the_background_refreshed_and_pinned(biped, tmp_path, monkeypatch):
    """A friction mode's missing library is requested (a job item with its slip signs), built by
    the background compiler under its slip-signed name and picked up by `refresh_all`; a pinned
    record with that name runs it (noted in the recording; another slip
    sign of the same mode, not pinned, runs on the generic kernels), and its eval gives the generic
    friction kernel's numbers to 1e-11 relative."""
    import time

    from walktune.sim import kernels as K

    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    flow = _flow(biped)
    x = _state(biped)
    mode = Mode(0b000011, 0, 0b01, (-1, 0))  # the right foot flat, slipping backward
    flow.set_mode(mode, x)
    flags, slip = flow.p[:20].copy(), flow.p[P.slice("slip")].copy()
    generic = [np.asarray(v).ravel() for v in flow._ks.function("eval", "joints_fric").call([x, flow.p])]
    monkeypatch.setenv("WALKTUNE_CACHE", str(cache))
    monkeypatch.setenv("WALKTUNE_SPECIALIZE", "1")
    ks = K.Kernels(biped)  # a fresh handle: nothing loaded yet
    monkeypatch.setattr(K.Kernels, "_loaded", {repr(biped.params): ks})
    assert ks.special_driver("joints_fric", flags, slip) is None  # missing: requested
    ks.request_special()  # its job file, and the detached background compiler
    so = library_path(biped, "joints_fric", name=special_name("joints_fric", flags, slip))
    job = json.loads(next(cache.glob("special-*.job")).read_text())
    assert job["items"] == [["joints_fric", [int(v) for v in flags], [-1, 0]]]
    deadline = time.time() + 600
    while (list(cache.glob("special-*.job")) or list(cache.glob("*.queued"))) and time.time() < deadline:
        time.sleep(0.5)
    assert so.name.startswith("special_joints_fric_a3s0m63f1_slipn0_") and so.exists()
    assert "removed the bad job" not in (cache / "background.log").read_text()
    assert so.name in K.Kernels.refresh_all()  # picked up between runs, its slip signs read back from the key
    assert ks.special_driver("joints_fric", flags, slip) is not None
    ks = K.Kernels(biped)
    with K.Kernels.recording() as used, K.Kernels.pinned({so.name}):
        assert ks.special_driver("joints_fric", flags, slip) is not None
        assert ks.special_driver("joints_fric", flags, np.array([1.0, 0.0])) is None  # not pinned: generic
    assert used == {so.name}
    fn = ca.external(f"wt_eval_{special_name('joints_fric', flags, slip)}", str(so))
    spe = [np.asarray(v).ravel() for v in fn.call([x, flow.p])]
    for a, s in zip(generic, spe):
        big = np.abs(a[np.abs(a) < 1e9]).max()
        assert np.abs(a - s).max() <= 1e-11 * big


def test_friction_modes_are_queued_in_a_job_of_their_own(monkeypatch, tmp_path):
    """An older walktune's compiler sharing the cache refuses a job with slip signs whole: the
    no-friction modes go in another job, which it still builds."""
    from types import SimpleNamespace

    import walktune.codegen.background as background
    from walktune.sim.kernels import Kernels

    jobs = []
    monkeypatch.setattr(background, "queue_special", lambda params, items: jobs.append(items))
    monkeypatch.setenv("WALKTUNE_SPECIALIZE", "1")
    ks = Kernels(SimpleNamespace(params=None))
    flags, slip = np.zeros(20), np.array([1.0, 0.0])
    ks._requests[("joints", flags.tobytes())] = ("joints", flags, None, tmp_path / "a.so")
    ks._requests[("joints_fric", flags.tobytes() + slip.tobytes())] = ("joints_fric", flags, slip, tmp_path / "b.so")
    ks._requests[("ideal", flags.tobytes())] = ("ideal", flags, None, tmp_path / "c.so")
    ks.request_special()
    assert [[so.name for *_, so in job] for job in jobs] == [["a.so", "c.so"], ["b.so"]]
