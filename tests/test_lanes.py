"""The lane C of an SX function (`walktune.stability.sensitivity.lanes`) against CasADi's own evaluation
of the same function, one direction at a time: every kind of operation the generator prints (vector
arithmetic, a lane vector over a scalar by its reciprocal, lane-by-lane functions, comparisons and
if-else), lane and scalar outputs."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from walktune.stability.sensitivity import lanes

from _lane_c import link, run

L = lanes.LANES


def _compiled(fn, tmp_path, *, lane_in, lane_out):
    src = lanes.prelude() + lanes.lane_c(fn, "f", lane_in=lane_in, lane_out=lane_out) + """
void call(const double **arg, double **res) { f(arg, res); }
"""
    return link([src], tmp_path, "f")


def test_tangent_lanes_match_casadi(tmp_path):
    x = ca.SX.sym("x", 3)
    v = ca.SX.sym("v", 3)
    a, b, c = x[0], x[1], x[2]
    f = ca.vertcat(ca.sin(a) * b / (1 + c ** 2), ca.sqrt(1 + a ** 2) - ca.exp(-b) + ca.atan2(a, c),
                   ca.fmax(a * b, 0.1) + ca.fabs(c) + ca.if_else(a > b, a * c, b / c),
                   ca.log(2 + ca.cos(b)) * ca.tanh(c) - 3.0 / (2 + a * a))
    df = ca.jtimes(f, x, v)
    # a lane output that does not depend on the direction, and nonlinear functions of tangent values
    extra = ca.vertcat(ca.sin(v[0]) * a, ca.fmax(v[1], 0) + ca.fabs(v[2]) * b, 2.5 + 0 * v[0])
    fn = ca.Function("t", [x, v], [ca.densify(f), ca.densify(df), ca.densify(extra)], {"cse": True})
    call = _compiled(fn, tmp_path, lane_in={1}, lane_out={1, 2})
    rng = np.random.default_rng(3)
    for xv in ([0.3, -0.7, 1.9], [1.2, 0.4, -0.8]):
        X = np.array(xv)
        V = rng.normal(size=(3, L))
        F, DF, EX = np.empty(4), np.empty((4, L)), np.empty((3, L))
        run(call, [X, np.ascontiguousarray(V)], [F, DF, EX])
        for lane in range(L):
            ref = [np.array(o).ravel() for o in fn(X, V[:, lane])]
            assert np.allclose(F, ref[0], rtol=1e-14, atol=0)
            assert np.allclose(DF[:, lane], ref[1], rtol=1e-13, atol=1e-15)
            assert np.allclose(EX[:, lane], ref[2], rtol=1e-14, atol=0)


def test_scalar_output_depending_on_a_lane_is_refused():
    x, v = ca.SX.sym("x"), ca.SX.sym("v")
    fn = ca.Function("t", [x, v], [x * v])
    with pytest.raises(ValueError, match="depends on a lane input"):
        lanes.lane_c(fn, "f", lane_in={1}, lane_out=set())
