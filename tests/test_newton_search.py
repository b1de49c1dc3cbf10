"""The Newton iteration both fixed-point searches share (`newton_search`), on maps whose fixed point,
Jacobian and step halving are known in closed form."""
import numpy as np

from walktune.stability.fixed_point import Linearization, newton_search
from walktune.stability.return_map import Crossing

A = np.array([[0.3, 0.1], [-0.2, 0.5]])
B = np.array([0.4, -0.1])
Z_STAR = np.linalg.solve(np.eye(2) - A, B)  # z* = A z* + B


def _affine(z):
    return Crossing(True, A @ z + B)


def _exact_dp(z, c, last):
    return Linearization(z, A, np.zeros((3, 2)), 0.0, True, c)


def test_an_affine_map_converges_in_one_full_step():
    z0 = np.array([1.0, 1.0])
    seen = []
    run = newton_search(z0, _affine(z0), tol=1e-12, max_iter=5, derivative=_exact_dp,
                        cross=lambda zn, lam, dz: (seen.append(lam) or _affine(zn), lam))
    assert np.allclose(run.z, Z_STAR, atol=1e-14) and run.iterations == 1 and run.reason == ""
    assert seen == [1.0] and run.last is not None and run.last.lam == 1.0 and run.last.kept == 1.0
    assert np.allclose(run.last.dz, Z_STAR - z0) and run.failed is None
    assert run.history[0] == np.linalg.norm(_affine(z0).z - z0) and run.history[-1] < 1e-12


def test_a_too_long_step_is_halved_and_the_search_reports_why_it_stops():
    """P(z) = z / 2 (fixed point 0) with a wrong DP of 3/4: Newton's dz = -F / (DP - 1) = -2 z overshoots
    to -z (the same residual, not smaller), half of it lands on 0 exactly; then a singular DP - I, and
    no iteration allowed, stop the search with their reasons."""
    z0 = np.array([1.0, -2.0])
    a = 0.5

    def line(z):  # P(z) = a z, fixed point 0; F = (a - 1) z
        return Crossing(True, a * z)

    def steep(z, c, last):
        return Linearization(z, np.eye(2) * 0.75, np.zeros((3, 2)), 0.0, True, c)

    lams = []
    run = newton_search(z0, line(z0), tol=1e-12, max_iter=3, derivative=steep,
                        cross=lambda zn, lam, dz: (lams.append(lam) or line(zn), None))
    assert lams == [1.0, 0.5] and np.allclose(run.z, 0.0, atol=1e-15) and run.iterations == 1

    def singular(z, c, last):
        return Linearization(z, np.eye(2), np.zeros((3, 2)), 0.0, True, c)

    stuck = newton_search(z0, line(z0), tol=1e-12, max_iter=3, derivative=singular,
                          cross=lambda zn, lam, dz: (line(zn), None))
    assert stuck.iterations == 0 and "singular" in stuck.reason and stuck.failed is not None and stuck.last is None
    short = newton_search(z0, line(z0), tol=1e-12, max_iter=0, derivative=steep,
                          cross=lambda zn, lam, dz: (line(zn), None))
    assert short.reason.startswith("residual") and "after 0 iterations" in short.reason
