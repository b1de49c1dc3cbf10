"""One lane library for a contact mode and its left-right mirror image (`walktune.stability.sensitivity.mirror`).

The mirror maps are involutions and agree with the mode encoder (`walktune.plant.mode.Mode`, every mode
enumerated); the plant's point function (`point.point_function`: the flow of eq. (7), the guards, the joint power
and their tangents) of a mode at mirrored inputs is the mirror of its mirror image's (CasADi's own evaluation of
the two SX functions, random state, parameters with different legs, tangents); and on the real strides of
tuned_efficient `joints` and Table II `ideal` from fig4 the exact stride Jacobian with the mirror equals the one
on every mode's own library to round-off (slow: both libraries of each pair)."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

import walktune as wt
from walktune.config import load_initial_states
from walktune.controller import gain_layout as GL
from walktune.model.symbolic import QD_NAMES, Q_NAMES
from walktune.plant.guards import BIG
from walktune.plant.layout import GUARDS, NX, P
from walktune.plant.mode import FLAGS, Mode
from walktune.stability.sensitivity import mirror, plant
from walktune.stability.sensitivity.compiled import mode_key
from walktune.stability.sensitivity.point import point_function

TOL = 1e-12


def _swap_bits(mask: int, pairs) -> int:
    """mask with the bits of each pair (i, j) exchanged."""
    out = mask
    for i, j in pairs:
        bi, bj = mask >> i & 1, mask >> j & 1
        out = out & ~(1 << i | 1 << j) | bj << i | bi << j
    return out


_CONSTRAINT_PAIRS = ((0, 2), (1, 3), (4, 5))  # toe_r/toe_l, heel_r/heel_l, knee_r/knee_l (CONSTRAINTS order)


def _modes():
    """Every mode: act, a subset of it sliding, fwd."""
    for act in range(64):
        for slide in range(64):
            if slide & ~act:
                continue
            for fwd in range(4):
                yield Mode(act, slide, fwd)


def _mirror_mode(m: Mode) -> Mode:
    return Mode(_swap_bits(m.act, _CONSTRAINT_PAIRS), _swap_bits(m.slide, _CONSTRAINT_PAIRS),
                _swap_bits(m.fwd, ((0, 1),)))


def test_mirror_orders_are_involutions():
    assert mirror.available()
    for order, n in ((mirror.STATE_ORDER, NX), (mirror.P_ORDER, P.size), (mirror.GUARD_ORDER, GUARDS.size),
                     (mirror.FLAG_ORDER, FLAGS.stop - FLAGS.start)):
        assert order is not None
        assert sorted(order) == list(range(n))
        assert np.array_equal(order[order], np.arange(n))
    assert set(mirror.P_ENTRIES) == set(P.names)


def test_the_mirror_needs_a_biped_with_shared_legs():
    from dataclasses import dataclass

    from walktune.model.params import BipedParams

    biped = wt.Biped.default()
    assert mirror.available(biped)

    @dataclass(frozen=True)
    class OneLegLonger(BipedParams):
        thigh_left: float = 0.25

    assert not mirror.available(wt.Biped(OneLegLonger()))  # its parameters name a leg of its own
    assert not plant.functions_for(wt.Biped(OneLegLonger()), "joints").mirrored(_p(Mode(57, 0, 0b10)))
    assert plant.functions_for(biped, "joints").mirrored(_p(Mode(57, 0, 0b10)))


def _p(mode: Mode) -> np.ndarray:
    """P's defaults with the flags of `mode`."""
    p = P.build({})
    p[FLAGS] = mode.flags()
    return p


def test_state_mirror_swaps_the_legs_by_name():
    swap = {"th1": "th4", "th2": "th5", "th3": "th6", "th4": "th1", "th5": "th2", "th6": "th3"}
    q = [Q_NAMES.index(swap.get(n, n)) for n in Q_NAMES]
    assert list(mirror.STATE_ORDER) == q + [9 + i for i in q]
    assert [QD_NAMES[i] for i in q] == ["d" + swap.get(n, n) for n in Q_NAMES]


def test_gain_table_mirror_swaps_the_legs():
    t = np.random.default_rng(5).normal(size=GL.N_TABLE)
    p = P.build({"gains": t})
    tm = P.get(mirror.mirror_p(p), "gains")
    assert np.array_equal(tm[:GL.N_TORSO], t[:GL.N_TORSO])
    for leg, state, col in itertools.product((0, 1), GL.LEG_STATES, range(GL.N_LEG)):
        assert tm[GL.table_index(leg, state, col)] == t[GL.table_index(1 - leg, state, col)]
    a = np.array([1.0, 2.0, 3.0, 4.0])  # toe_r, heel_r, toe_l, heel_l
    assert np.array_equal(P.get(mirror.mirror_p(P.build({"anchors": a})), "anchors"), [3.0, 4.0, 1.0, 2.0])


def test_flag_mirror_is_the_mirror_modes_flags_for_every_mode():
    seen = 0
    for m in _modes():
        mm = _mirror_mode(m)
        assert np.array_equal(mirror.mirror_flags(m.flags()), mm.flags()), m
        assert mm.leg_states() == m.leg_states()[::-1]
        same = np.array_equal(m.flags(), mm.flags())
        # one library per pair: exactly one of a mode and its (different) mirror image is canonical
        assert mirror.canonical(m.flags()) != mirror.canonical(mm.flags()) or same
        assert mirror.canonical(m.flags()) or not same
        seen += 1
    assert seen == 3 ** 6 * 4
    # the stride's pairs (docs/optimisation.md): the modes of the step after a right heel strike keep their own
    stance, swing = Mode(54, 0, 0b01), Mode(57, 0, 0b10)
    assert mode_key(mirror.mirror_flags(stance.flags())) == mode_key(swing.flags()) == "a57s0m31f2"
    assert mirror.canonical(stance.flags()) and not mirror.canonical(swing.flags())


def test_a_pair_shares_the_canonical_modes_library_by_its_own_name():
    pf = plant.functions_for(wt.Biped.default(), "joints")
    p = _p(Mode(57, 0, 0b10))
    pm = mirror.mirror_p(p)
    assert pf.mirrored(p) and not pf.mirrored(pm)
    so, _ = pf.library_for(p)
    assert so == pf.library_for(pm)[0] == pf.lane_library(pm)[0] != pf.lane_library(p)[0]
    assert "_a54s0m47f1_" in so.name  # the library is named (keyed) by the flags it is specialized to


def _random_inputs(rng):
    """(x (18,), p (NP,), v (18,), w (NP,)): a configuration near fig4's (random rates), p with different legs (gains, actuators,
    controller-model errors, slip signs), random tangents."""
    biped = wt.Biped.default()
    q = wt.initial_state("fig4", biped)  # (9,)
    x = np.r_[q + 0.05 * rng.normal(size=9), rng.normal(0.0, 0.5, size=9)]
    table = np.abs(rng.normal(50.0, 20.0, size=GL.N_TABLE))
    p = P.build({"gains": table, "anchors": rng.normal(0.0, 0.3, size=4), "fx": 3.0, "fy": -2.0,
                 "slope": 0.02, "err_M": 1.0 + 0.05 * rng.normal(size=81), "err_A": 1.0 + 0.05 * rng.normal(size=90),
                 "u_max": rng.uniform(80.0, 150.0, size=6), "w_noload": rng.uniform(8.0, 20.0, size=6),
                 "rotor": rng.uniform(0.0, 0.05, size=6), "visc": rng.uniform(0.0, 0.5, size=6),
                 "coulomb": rng.uniform(0.0, 0.5, size=6), "copper": rng.uniform(0.0, 0.01, size=6),
                 "u_hold": rng.normal(0.0, 20.0, size=6), "mu": 0.7, "slip": [1.0, -1.0]})
    v, w = rng.normal(size=NX), rng.normal(size=P.size)
    return x, p, v, w


def _rel(a, b) -> float:
    a, b = np.asarray(a, float).ravel(), np.asarray(b, float).ravel()
    keep = ~((a == BIG) & (b == BIG))  # a guard that cannot fire in the mode: the constant BIG in both
    a, b = a[keep], b[keep]
    return float(np.abs(a - b).max() / max(np.abs(a).max(), 1e-300)) if a.size else 0.0


def _equivariance(variant: str, mode: Mode, seed: int) -> list[float]:
    """The largest relative differences of the six outputs of a mode's point function at (x, p, v, w) and of
    its mirror image's at the mirrored inputs, un-mirrored (the flow and guards through S, Sg; the power as is)."""
    biped = wt.Biped.default()
    own = point_function(biped, variant, mode.flags())
    other = point_function(biped, variant, _mirror_mode(mode).flags())
    rng = np.random.default_rng(seed)
    for _ in range(50):  # inputs where some joint's power is positive (where every u omega is negative, the power
        # max(u omega, 0) summed is only a locked knee's round-off term, whose sign either evaluation may flip)
        x, p, v, w = _random_inputs(rng)
        p[FLAGS] = mode.flags()
        a = [np.array(o).ravel() for o in own(x, p, v, w)]
        if a[4][0] > 1.0:
            break
    assert a[4][0] > 1.0
    S, Sp, Sg = mirror.STATE_ORDER, mirror.P_ORDER, mirror.GUARD_ORDER
    b = [np.array(o).ravel() for o in other(x[S], p[Sp], v[S], w[Sp])]
    inv_s, inv_g = np.argsort(S), np.argsort(Sg)
    back = [b[0][inv_s], b[1][inv_s], b[2][inv_g], b[3][inv_g], b[4], b[5]]
    assert np.isfinite(np.concatenate(a)).all()
    return [_rel(x1, y1) for x1, y1 in zip(a, back)]


@pytest.mark.parametrize("variant, mode", [("ideal", Mode(19, 0, 0b01)), ("joints", Mode(54, 0, 0b01)),
                                           ("qp1", Mode(19, 1, 0b01))])
def test_point_function_is_mirror_equivariant(variant, mode):
    assert max(_equivariance(variant, mode, 11)) <= TOL


@pytest.mark.slow
@pytest.mark.parametrize("variant, mode", [("slide", Mode(19, 1, 0b01)), ("qp", Mode(51, 0b11, 0b10)),
                                           ("joints_act_err_ground_fric", Mode(54, 0, 0b01)),
                                           ("held", Mode(54, 0, 0b01)), ("ideal_err", Mode(51, 0, 0b10))])
def test_point_function_is_mirror_equivariant_in_the_other_variants(variant, mode):
    assert max(_equivariance(variant, mode, 12)) <= TOL


_GAITS = {"joints": ("tuned_efficient", "joints"), "ideal": ("table2", "ideal")}


@pytest.fixture(scope="module", params=sorted(_GAITS))
def stride_pair(request):
    """(P, z, the traced stride's phases (`stride._phases`), StrideJacobian on every mode's own library, StrideJacobian with the mirror) of a
    gait from fig4, with gain-table tangent columns of both legs and the work."""
    from walktune.stability import prepare
    from walktune.stability.sensitivity import stride

    gname, actuation = _GAITS[request.param]
    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path(gname))
    Pm, z0 = prepare(biped, gains, wt.initial_state("fig4", biped), actuation=actuation,
                     touching=load_initial_states()["fig4"].contact)
    assert Pm is not None
    z0 = np.asarray(z0, float)
    W = np.zeros((P.size, 6))
    for c, (leg, state, col) in enumerate([(0, 1, GL.K_HIP), (1, 1, GL.K_HIP), (0, 2, GL.TH_L), (1, 2, GL.TH_L),
                                           (0, 3, GL.B_KNEE), (1, 3, GL.B_KNEE)]):
        W[P.index("gains", GL.table_index(leg, state, col)), c] = 1.0
    traced = stride._rollout(Pm, z0, None)
    own = stride.stride_jacobian(Pm, z0, extra_W=W, work=True, traced=traced, mirror=False)
    mirrored = stride.stride_jacobian(Pm, z0, extra_W=W, work=True, traced=traced)
    return Pm, z0, stride._phases(*traced), own, mirrored


@pytest.mark.slow
def test_mirrored_stride_jacobian_equals_the_own_libraries(stride_pair):
    _, _, phases, own, mirrored = stride_pair
    events = [e for e in phases if e["located"] is not None]
    flags = [np.asarray(e["p_old"], float)[FLAGS] for e in events]
    assert any(not mirror.canonical(f) for f in flags)  # the stride passes modes served by their mirror image
    assert own.events == mirrored.events and own.steps == mirrored.steps
    for a, b in [(own.A, mirrored.A), (own.dstate, mirrored.dstate), (own.dperiod, mirrored.dperiod),
                 (own.extra, mirrored.extra), (own.C, mirrored.C), *zip(own.per_event, mirrored.per_event)]:
        assert _rel(a, b) <= TOL
    assert own.work is not None and mirrored.work is not None
    for key in ("work", "dwork", "distance", "ddistance", "cot_positive", "dcot_positive"):
        assert _rel(own.work[key], mirrored.work[key]) <= TOL, key


@pytest.mark.slow
def test_mirrored_kernels_equal_the_own_library_phase_by_phase(stride_pair):
    Pm, _, phases, _, _ = stride_pair
    rng = np.random.default_rng(3)
    checked = 0
    for ev in phases:
        p = np.asarray(ev["p_old"], float)
        pf = plant.functions_for(Pm.biped, ev["variant_old"])
        if ev["located"] is None or not pf.mirrored(p):
            continue
        own, mirrored = pf.kernels("lanes", p, mirror=False), pf.kernels("lanes", p)
        assert isinstance(mirrored, mirror.MirroredLaneKernels) and mirrored.so != own.so
        Xs, H = ev["steps"]
        V, W = rng.normal(size=(NX, 6)), np.zeros((P.size, 6))
        W[P.slice("gains")] = rng.normal(size=(GL.N_TABLE, 6))
        W[P.slice("anchors")] = rng.normal(size=(4, 6))
        (va, pa), (vb, pb) = own.replay(p, Xs, H, V, W, path=True), mirrored.replay(p, Xs, H, V, W, path=True)
        assert _rel(va, vb) <= TOL and _rel(pa, pb) <= TOL
        for a, b in zip(own.event_tangent(ev["x_in"], p, V, W), mirrored.event_tangent(ev["x_in"], p, V, W)):
            assert _rel(a, b) <= TOL
        assert _rel(own.rk4_rate(Xs[-1], p, H[-1]), mirrored.rk4_rate(Xs[-1], p, H[-1])) <= TOL
        # the library is specialized to its flags: another mode's p is refused, not evaluated
        with pytest.raises(ValueError, match="another contact mode"):
            mirrored.replay(mirror.mirror_p(p), Xs, H, V, W)
        checked += 1
    assert checked


def test_a_study_score_takes_every_modes_own_lane_library(monkeypatch):
    """A study's exact floquet_max score (`stability_scores`, exact and exact_quick) loads every contact mode's own
    lane library, never a mirror image's (`stride.OWN_LANES`): the scores a journal holds come out the same to the
    bit when the study resumes. On Table II from fig6 in `ideal`, which limps (the stride's rule: both halves of the
    stride, so modes the mirror would serve)."""
    from walktune.stability.scores import stability_scores
    from walktune.stability.sensitivity import stride
    from walktune.stability.sensitivity.plant import PlantFunctions

    from walktune.stability.return_map import BipedReturnMap, strikes_of

    assert stride.OWN_LANES == "lanes_own"
    biped = wt.Biped.default()
    g = wt.Gains.from_yaml(wt.config.resolve_gains_path("table2_slow"))
    res = wt.simulate(biped, g, wt.initial_state("fig6", biped), duration=10.0, actuation="ideal",
                      touching=load_initial_states()["fig6"].contact)
    hits = strikes_of(res.events, "r")
    P = BipedReturnMap(biped=biped, gains=g, actuation="ideal", q_ref=hits[-1].q, qdot_ref=hits[-1].qdot,
                       period_guess=hits[-1].t - hits[-2].t)
    calls: list[tuple[str, bool, bool]] = []
    original = PlantFunctions.kernels

    def recording(self, kind, p, *, mirror=True):
        calls.append((kind, mirror, mirror and self.mirrored(p)))
        return original(self, kind, p, mirror=mirror)

    monkeypatch.setattr(PlantFunctions, "kernels", recording)
    for method in ("exact_quick", "exact"):
        calls.clear()
        score = stability_scores(None, g, res, actuation="ideal", slope=0.0, names=["floquet_max"], method=method)
        assert 0.0 < score["floquet_max"] < 1.0
        assert calls and all(kind == "lanes" and not mirror for kind, mirror, _ in calls), (method, calls[:3])
    calls.clear()
    stride.stride_jacobian(P, P.coords.reduce(hits[-1].q, hits[-1].qdot))  # the default: the mirror serves some
    assert any(served for _, _, served in calls)  # of this limping stride's modes
