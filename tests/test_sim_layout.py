"""The declared layouts of the kernels' vectors (p, guards, aux) round-trip
and match what the compiled kernels read and emit."""
import numpy as np
import pytest

import walktune as wt
from walktune.controller.model_error import ControllerModel
from walktune.plant.gains import gain_table
from walktune.plant.layout import NX
from walktune.sim import kernels as K
from walktune.plant.layout import AUX, FORCE_ROWS, GUARDS, Entry, Layout, P


@pytest.mark.parametrize("layout", [P, GUARDS, AUX])
def test_layout_round_trips(layout):
    rng = np.random.default_rng(3)
    values = {e.name: rng.normal(size=e.size) for e in layout.entries}
    vec = layout.pack(values)
    assert vec.shape == (layout.size,)
    back = layout.unpack(vec)
    assert list(back) == list(layout.names)
    for name, v in values.items():
        assert np.array_equal(back[name], v)
        assert np.array_equal(layout.get(vec, name), v)
    # offsets are contiguous, cover the vector, and invert
    stop = 0
    for e in layout.entries:
        s = layout.slice(e.name)
        assert s.start == stop and s.stop - s.start == e.size and e.unit and e.doc
        stop = s.stop
        for i in range(e.size):
            assert layout.name_of(layout.index(e.name, i)) == (e.name, i)
    assert stop == layout.size


def test_layout_rejects_bad_names_and_sizes():
    with pytest.raises(ValueError):
        Layout("x", (Entry("a", 1, "m", "a"), Entry("a", 2, "m", "b")))
    with pytest.raises(KeyError, match="no entry 'nope'"):
        P.slice("nope")
    with pytest.raises(IndexError):
        P.index("slope", 1)
    with pytest.raises(KeyError):
        P.pack({"nope": 1.0})
    with pytest.raises(ValueError, match=rf"expected shape \({GUARDS.size},\)"):
        GUARDS.unpack(np.zeros(GUARDS.size + 1))


def test_controller_model_entries_fit_the_layout():
    m = ControllerModel.perturbed(0.1, seed=4)
    e = m.entries()
    for name, v in e.items():
        assert v.shape == (P.entry(name).size,)
    p = P.pack(e)
    assert np.array_equal(P.get(p, "err_M").reshape(9, 9), m.M_scale)
    assert np.array_equal(P.get(p, "err_A").reshape(10, 9), m.A_scale)


def test_compiled_kernels_have_the_declared_sizes():
    ks = K.Kernels.for_biped(wt.Biped.default())
    f = ks.function("eval", "ideal")
    assert f.nnz_in(0) == NX and f.nnz_in(1) == P.size
    assert f.nnz_out(1) == GUARDS.size and f.nnz_out(2) == AUX.size


def test_kernel_outputs_sit_where_the_layout_says(biped, table2):
    """Guards and aux entries against independent numpy computations: the
    free points' gaps, the fall guards, the joint rates, the gap
    accelerations of free points, and the constraint-force rows."""
    rng = np.random.default_rng(8)
    q = wt.initial_state("fig4", biped).copy()
    q[1] += 0.05  # lift the biped: every foot point free
    qd = rng.normal(size=9) * 0.3
    p = P.pack({"gains": gain_table(table2), "h_min": 0.8, "baumgarte": 100.0, "fwd": 1,
                "err_M": 1, "err_A": 1})
    k = K.Kernels.for_biped(biped).kernel("eval", "ideal")
    k.args[0][:] = np.r_[q, qd]
    k.args[1][:] = p
    k.run()
    xdot, g, aux = (r.copy() for r in k.res)
    gaps = biped.gaps(q)
    assert np.allclose(GUARDS.get(g, "contact"), gaps, atol=1e-12)      # free: the gaps, m / rad
    pts = biped.points(q)
    assert GUARDS.get(g, "fall")[0] == pytest.approx(pts["com"][1] - 0.8, abs=1e-12)
    assert np.allclose(GUARDS.get(g, "fall")[1:], [pts["knee_r"][1], pts["knee_l"][1]], atol=1e-12)
    assert np.allclose(AUX.get(aux, "omega"), biped.E.T @ qd, atol=1e-12)
    A, _ = biped.constraint_rows(q, qd)
    # free flight: zero multipliers; the gap accelerations are A qdd + Adot qd
    assert np.allclose(AUX.get(aux, "lam"), 0.0, atol=1e-9)
    eps = 1e-6
    qdd = xdot[9:]
    A2, _ = biped.constraint_rows(q + eps * qd, qd)
    Adot_qd = (A2 - A) / eps @ qd
    gdd = np.r_[(A @ qdd + Adot_qd)[0:4], (A @ qdd + Adot_qd)[8:10]]
    assert np.allclose(AUX.get(aux, "gdd"), gdd, atol=1e-4)
    assert FORCE_ROWS == (0, 1, 2, 3, 8, 9)  # the normal and knee rows of ROWS
    # the geometric entries the mode selection reads
    assert np.allclose(AUX.get(aux, "gap"), gaps, atol=1e-12)
    assert np.allclose(AUX.get(aux, "gap_rate"), (A @ qd)[list(FORCE_ROWS)], atol=1e-12)
    assert np.allclose(AUX.get(aux, "tangential"), biped.tangential(q), atol=1e-12)
    t = np.array([1.0, 0.0])
    assert np.allclose(AUX.get(aux, "ahead"), [t @ (pts["ankle_r"] - pts["hip"]), t @ (pts["ankle_l"] - pts["hip"])],
                       atol=1e-12)


def test_model_kernel_gives_eq5_terms(biped):
    """The compiled M and A of the impacts equal the model's (numpy through CasADi's SX)."""
    from walktune.sim.flow import Flow
    from walktune.plant.mode import Mode

    rng = np.random.default_rng(2)
    x = np.r_[wt.initial_state("fig4", biped) + rng.normal(size=9) * 0.05, rng.normal(size=9)]
    flow = Flow(biped, wt.Gains.from_yaml(__import__("walktune.config.paths", fromlist=["x"]).repo_configs_dir()
                                          / "gains" / "table2.yaml"),
                actuation="ideal", slope=0.05, baumgarte=100.0, h_min=0.8, blend_states=True, err=None,
                sliding=wt.Sliding.QP)
    flow.set_mode(Mode(0), x)
    M, A = flow.model(x)
    assert np.allclose(M, biped.mass_matrix(x[:9]), atol=1e-12)
    assert np.allclose(A, biped.constraint_rows(x[:9], x[9:], 0.05)[0], atol=1e-12)


# the declared defaults of P ---------------------------------------------------

def test_every_p_entry_has_a_default_of_its_size():
    for e in P.entries:
        d = P.default(e.name)
        assert d.shape == (e.size,), e.name
        assert not np.isnan(d).any(), e.name
    assert P.build({}).shape == (P.size,)


def test_p_defaults_are_the_paper_world_of_their_sources():
    """The defaults against where each world lives: flat ground
    (terrain_entries of no terrain), the exact controller model, the 'paper'
    robot's actuators, SimOptions' numerics, no push, feet that never slip."""
    from walktune.plant.terrain import terrain_entries
    from walktune.robot.profile import load_robot

    for name, value in terrain_entries(None).items():
        assert np.array_equal(P.default(name), np.broadcast_to(value, (P.entry(name).size,))), name
    for name, value in {**ControllerModel.exact().entries(), **load_robot("paper").kernel_entries()}.items():
        assert np.array_equal(P.default(name), value), name
    opt = wt.SimOptions()
    assert P.default("baumgarte")[0] == opt.baumgarte and P.default("h_min")[0] == opt.h_min
    assert P.default("blend_states")[0] == float(opt.blend_states)
    assert P.default("fx")[0] == P.default("fy")[0] == 0.0
    assert P.default("mu")[0] == np.inf and not P.default("slip").any() and not P.default("u_hold").any()


def test_filled_refuses_unknown_and_missing_entries():
    lay = Layout("x", (Entry("a", 2, "m", "a", 1.5), Entry("b", 1, "s", "b")))
    assert np.array_equal(lay.build({"b": 3.0}), [1.5, 1.5, 3.0])
    assert np.array_equal(lay.build({"a": [0.0, 2.0], "b": 3.0}), [0.0, 2.0, 3.0])
    with pytest.raises(KeyError, match=r"entries \['b'\] have no default"):
        lay.filled({"a": 1.0})
    with pytest.raises(KeyError, match=r"no entries \['c'\]"):
        lay.filled({"b": 1.0, "c": 2.0})
    with pytest.raises(KeyError, match="declares no default"):
        lay.default("b")
    with pytest.raises(ValueError, match="size 2 but a default of 3"):
        Layout("y", (Entry("a", 2, "m", "a", (1.0, 2.0, 3.0)),))


def test_optimiser_p_is_the_layout_defaults_where_it_sets_nothing(biped):
    """parameters_of on numbers against P.build of what it sets: every
    other entry (push, terrain, model error, actuators, friction) is the
    layout's default."""
    import casadi as ca

    from walktune.optimize._sim import FlowFactory

    ff = FlowFactory(biped)
    rng = np.random.default_rng(5)
    flags, table, anchors = rng.integers(0, 2, 20).astype(float), rng.normal(size=67), rng.normal(size=4)
    p = np.asarray(ca.DM(ff.parameters_of(ca.DM(flags), ca.DM(table), ca.DM(anchors)))).ravel()
    want = P.build({"act": flags[0:6], "slide": flags[6:12], "mon": flags[12:18], "fwd": flags[18:20],
                    "gains": table, "anchors": anchors, "baumgarte": ff.baumgarte, "h_min": ff.h_min,
                    "blend_states": ff.blend_states})
    assert np.array_equal(p, want)


def test_a_new_p_entry_with_a_default_needs_no_edit_in_the_optimiser(biped, monkeypatch):
    """A layout with one more entry (a default of 3 numbers) in the middle:
    the optimiser's p has it, at its place, and every other entry as before."""
    import casadi as ca

    from walktune.optimize import _sim
    from walktune.optimize._sim import FlowFactory

    ff = FlowFactory(biped)
    args = (ca.DM.zeros(20), ca.DM(np.arange(67.0)), ca.DM([1.0, 2.0, 3.0, 4.0]))
    old = np.asarray(ca.DM(ff.parameters_of(*args))).ravel()
    entries = list(P.entries)
    k = P.names.index("fx")
    grown = Layout("p", tuple(entries[:k] + [Entry("extra", 3, "1", "a new entry", (7.0, 8.0, 9.0))] + entries[k:]))
    monkeypatch.setattr(_sim, "P", grown)
    new = np.asarray(ca.DM(ff.parameters_of(*args))).ravel()
    s = grown.slice("extra")
    assert new.shape == (P.size + 3,)
    assert np.array_equal(new[s], [7.0, 8.0, 9.0])
    assert np.array_equal(np.r_[new[:s.start], new[s.stop:]], old)


def test_simulator_p_is_the_layout_defaults_where_it_sets_nothing(biped, table2):
    """A rollout's p before any mode: what Flow sets (gains, numerics, slope,
    the ground's entries) over the layout's defaults, nothing else."""
    from walktune.sim.flow import Flow

    f = Flow(biped, table2, actuation="joints", slope=0.02, baumgarte=80.0, h_min=0.7, blend_states=False,
             err=None, sliding=wt.Sliding.QP)
    want = P.build({"gains": gain_table(table2), "slope": 0.02, "baumgarte": 80.0, "h_min": 0.7,
                    "blend_states": 0.0})
    assert np.array_equal(f.p, want)
