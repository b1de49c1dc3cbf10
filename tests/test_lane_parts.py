"""A lane function split into parts (`lanes.lane_parts`, what the lane libraries compile: `compiled.source`)
against CasADi's own evaluation of the same function, one direction at a time, and the same parts compiled in
one translation unit and in one unit per part (separate compilers, then linked): the same doubles, bit for bit.
The parts' cuts pass live values of every kind (scalars, lane vectors, a scalar whose reciprocal the next part
needs again)."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from walktune.stability.sensitivity import lanes

from _lane_c import joints_phases, link, run

L = lanes.LANES


def _function() -> ca.Function:
    x = ca.SX.sym("x", 3)
    v = ca.SX.sym("v", 3)
    a, b, c = x[0], x[1], x[2]
    d = 1 + c ** 2  # a scalar divisor of tangents in several parts
    f = ca.vertcat(ca.sin(a) * b / d, ca.sqrt(1 + a ** 2) - ca.exp(-b) + ca.atan2(a, c),
                   ca.fmax(a * b, 0.1) + ca.fabs(c) + ca.if_else(a > b, a * c, b / c),
                   ca.log(2 + ca.cos(b)) * ca.tanh(c) - 3.0 / (2 + a * a), (a * b + c) / d, ca.cos(a * c) / d)
    df = ca.jtimes(f, x, v)
    extra = ca.vertcat(ca.sin(v[0]) * a, ca.fmax(v[1], 0) + ca.fabs(v[2]) * b, 2.5 + 0 * v[0])
    return ca.Function("t", [x, v], [ca.densify(f), ca.densify(df), ca.densify(extra)], {"cse": True})


@pytest.mark.parametrize("parts", [2, 5])
def test_parts_match_casadi_and_their_grouping_changes_no_double(tmp_path, parts):
    fn = _function()
    main, bodies = lanes.lane_parts(fn, "f", lane_in={1}, lane_out={1, 2}, parts=parts)
    assert len(bodies) == parts
    assert all(f"f_part{j}(arg, res, ws, wv);" in main for j in range(parts))
    tail = main + "\nvoid call(const double **arg, double **res) { f(arg, res); }\n"
    pre = lanes.prelude()
    one = link([pre + "".join(bodies) + tail], tmp_path, "one")
    each = link([pre + b for b in bodies] + [pre + tail], tmp_path, "each")
    rng = np.random.default_rng(5)
    for xv in ([0.3, -0.7, 1.9], [1.2, 0.4, -0.8], [-0.9, 2.1, 0.5]):
        X = np.array(xv)
        V = np.ascontiguousarray(rng.normal(size=(3, L)))
        got = []
        for call in (one, each):
            F, DF, EX = np.empty(6), np.empty((6, L)), np.empty((3, L))
            run(call, [X, V], [F, DF, EX])
            got.append((F, DF, EX))
        for a, b in zip(*got):
            assert np.array_equal(a, b)  # the same parts in one unit or in one unit each: bit for bit
        F, DF, EX = got[0]
        for lane in range(L):
            ref = [np.array(o).ravel() for o in fn(X, V[:, lane])]
            assert np.allclose(F, ref[0], rtol=1e-14, atol=0)
            assert np.allclose(DF[:, lane], ref[1], rtol=1e-13, atol=1e-15)
            assert np.allclose(EX[:, lane], ref[2], rtol=1e-14, atol=0)


def test_every_part_holds_instructions_and_the_ends_pass_nothing():
    """With as many parts as a tenth of the instructions, every part holds some; the first part loads nothing
    (nothing is live before the first instruction) and the last stores nothing (nothing is read after it)."""
    fn = _function()
    parts = max(2, fn.n_instructions() // 10)
    _, bodies = lanes.lane_parts(fn, "f", lane_in={1}, lane_out={1, 2}, parts=parts)
    assert len(bodies) == parts
    assert all(" = " in b.split("(void)ws; (void)wv;", 1)[1] for b in bodies)
    assert "= ws[" not in bodies[0] and "= wv[" not in bodies[0]
    assert "  ws[" not in bodies[-1] and "  wv[" not in bodies[-1]


def test_parts_must_be_positive():
    with pytest.raises(ValueError, match="parts = 0"):
        lanes.lane_parts(_function(), "f", lane_in={1}, lane_out={1, 2}, parts=0)


@pytest.mark.slow
def test_a_mode_library_in_two_units_is_the_one_unit_library_bit_for_bit(tmp_path):
    """A `joints` mode's lane library as the lane libraries compile it (`compiled.source`: UNITS units, their
    compilers at once, linked) against the same C in one unit: the replay of a traced phase's RK4 steps with
    its path, the event tangent and the power's tangents, equal bit for bit."""
    from walktune.codegen.cache import seal
    from walktune.stability.sensitivity import compiled, plant
    from walktune.stability.sensitivity.compiled import LaneKernels, _compile

    biped, phases = joints_phases()
    ev = next(e for e in phases if e["located"] is not None
              and plant.functions_for(biped, e["variant_old"]).variant == "joints")
    p = np.asarray(ev["p_old"], float)
    Xs, H = ev["steps"]
    fn = plant.functions_for(biped, "joints").lane_library(p)[1]()
    two, one = compiled.source(fn), compiled.source(fn, units=1)
    assert len(two) == compiled.UNITS == 2 and len(one) == 1 and compiled.parts(fn) > 20
    kernels = []
    for tag, units in (("two", two), ("one", one)):
        folder = tmp_path / tag
        folder.mkdir(mode=0o700)
        (folder / "build").mkdir()
        seal(_compile(units, "lanes_test", folder / "build"), folder / "lanes_test.so")
        kernels.append(LaneKernels(folder / "lanes_test.so", lambda: fn))  # sealed: loaded, not built
    rng = np.random.default_rng(11)
    V, Vs = rng.normal(size=(18, 6)), rng.normal(size=(18, 6, len(H)))
    W = np.zeros((plant.NP, 6))
    W[20:87] = rng.normal(size=(67, 6))
    out = [k.replay(p, Xs, H, V, W, path=True) + k.event_tangent(ev["x_in"], p, V, W)
           + k.powers(p, np.asarray(Xs), Vs, W) for k in kernels]
    for a, b in zip(*out):
        assert np.array_equal(a, b)
