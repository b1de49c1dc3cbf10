"""IPOPT's iteration callback base (`walktune.optimize.ipopt.IterationCallback`), on an NLP with a closed-form
solution: min s (x - 1)^2 + s (y - 2)^2 s.t. x + y = 1 (s the objective's scale) has x = 0, y = 1, f = 2."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from walktune.optimize.ipopt import IterationCallback

SCALE = 100.0


class _Record(IterationCallback):
    def __init__(self, stop_at: int | None = None) -> None:
        self.rows: list[tuple] = []
        self.stop_at = stop_at
        super().__init__("wt_test_iteration", nx=2, ng=1, obj_scale=SCALE)

    def iteration(self, it, x, f, g):
        self.rows.append((it, x.copy(), f, g.copy()))
        return self.stop_at is not None and it >= self.stop_at


def _solve(cb: _Record):
    X = ca.MX.sym("x", 2)
    f = SCALE * ((X[0] - 1) ** 2 + (X[1] - 2) ** 2)
    solver = ca.nlpsol("wt_test_cb", "ipopt", {"x": X, "f": f, "g": X[0] + X[1]},
                       {"iteration_callback": cb, "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    sol = solver(x0=[3.0, -4.0], lbg=1.0, ubg=1.0)
    return solver.stats(), np.array(sol["x"]).ravel()


def test_each_iteration_sees_ipopts_point_its_unscaled_objective_and_constraints():
    cb = _Record()
    stats, x = _solve(cb)
    assert stats["success"]
    its = [r[0] for r in cb.rows]
    assert its == list(range(len(its))) and len(its) == stats["iter_count"] + 1  # iteration 0 is the start
    np.testing.assert_allclose(cb.rows[0][1], [3.0, -4.0])
    for _, xi, fi, gi in cb.rows:  # f unscaled, g the constraint, at the point reported with them
        assert fi == pytest.approx((xi[0] - 1) ** 2 + (xi[1] - 2) ** 2, rel=1e-12, abs=1e-15)
        assert gi[0] == pytest.approx(xi[0] + xi[1], rel=1e-12, abs=1e-15)
    np.testing.assert_allclose(cb.rows[-1][1], x)
    np.testing.assert_allclose(x, [0.0, 1.0], atol=1e-7)
    assert cb.rows[-1][2] == pytest.approx(2.0, rel=1e-7)


def test_a_true_return_stops_ipopt():
    cb = _Record(stop_at=0)
    stats, _ = _solve(cb)
    assert stats["return_status"] == "User_Requested_Stop"
    assert [r[0] for r in cb.rows] == [0]
