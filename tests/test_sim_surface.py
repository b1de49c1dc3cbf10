"""The arriving foot points moved onto the ground before the impact
(`walktune.sim.surface.onto_surface`), checked on the biped's own model
(numpy/CasADi mass matrix, rows and gaps, not the simulator's kernels):
the arriving point ends on the ground to second order, the held points do
not move, the move is the mass-metric least one (against the full KKT
system of that least-distance problem, solved separately), its derivative
matches central differences, and points too deep or above the ground are
left alone."""
import numpy as np

import walktune as wt
from walktune.sim.initial import settle_on_ground
from walktune.sim.surface import onto_surface

_FEET = ("toe_r", "heel_r", "toe_l", "heel_l")
HELD = 0b000011  # toe_r, heel_r (CONSTRAINTS order)
TOE_L = 2


def _model(biped, q):
    return biped.mass_matrix(q), biped.constraint_rows(q, np.zeros(9))[0]


def _penetrating(biped, depth):
    """A configuration with both feet on flat ground, then moved so that
    toe_l is `depth` m below it (right foot's points off by ~1e-9)."""
    q = settle_on_ground(biped, wt.initial_state("fig4", biped), _FEET, 0.0)
    rng = np.random.default_rng(3)
    d = rng.normal(size=9)
    grad = biped.constraint_rows(q, np.zeros(9))[0][TOE_L]
    d -= (grad @ d - 1.0) * grad / (grad @ grad)  # toe_l's gap falls 1 m per unit of d (to first order)
    out = q - depth * d
    assert -1.01 * depth < biped.gaps(out)[TOE_L] - biped.gaps(q)[TOE_L] < -0.99 * depth
    return out


def test_the_arriving_point_ends_on_the_ground_and_the_held_ones_stay():
    biped = wt.Biped.default()
    q = _penetrating(biped, 5e-9)
    g = biped.gaps(q)
    assert g[TOE_L] < -4e-9
    q_on, _ = onto_surface(q, g, *_model(biped, q), held=HELD, arrivals=[TOE_L], depth=1e-5)
    assert abs(biped.gaps(q_on)[TOE_L]) < 1e-15
    before, after = biped.points(q), biped.points(q_on)
    for name in ("toe_r", "heel_r"):  # the held points: no normal nor tangential move
        assert np.abs(after[name] - before[name]).max() < 1e-15
    assert 0 < np.abs(q_on - q).max() < 1e-7


def test_the_move_is_the_least_in_the_mass_metric():
    """Against the KKT system of min 1/2 dq^T M dq s.t. C dq = r (the
    arriving point's normal row to -gap, the held points' normal and
    no-slip rows to 0), solved as one least-squares system."""
    biped = wt.Biped.default()
    q = _penetrating(biped, 3e-9)
    g = biped.gaps(q)
    M, A = _model(biped, q)
    q_on, _ = onto_surface(q, g, M, A, held=HELD, arrivals=[TOE_L], depth=1e-5)
    C = A[[2, 0, 1, 4, 5]]  # n_toe_l; n_toe_r, n_heel_r, t_toe_r, t_heel_r (ROWS order)
    r = np.r_[-g[TOE_L], np.zeros(4)]
    K = np.block([[M, C.T], [C, np.zeros((5, 5))]])
    sol = np.linalg.lstsq(K, np.r_[np.zeros(9), r], rcond=None)[0]
    assert np.allclose(q_on - q, sol[:9], rtol=1e-6, atol=2e-15)  # (q + dq) - q: round-off of q (~1)


def test_its_derivative_matches_central_differences():
    biped = wt.Biped.default()
    q = _penetrating(biped, 1e-7)

    def move(qq):
        return onto_surface(qq, biped.gaps(qq), *_model(biped, qq), held=HELD, arrivals=[TOE_L], depth=1e-5)[0]

    _, J = onto_surface(q, biped.gaps(q), *_model(biped, q), held=HELD, arrivals=[TOE_L], depth=1e-5)
    h = 1e-9  # toe_l stays below the ground on both sides
    fd = np.column_stack([(move(q + h * e) - move(q - h * e)) / (2 * h) for e in np.eye(9)])
    # J drops the rows' own change, of the order of the gap (1e-7) times their curvature
    # (measured 4e-7, mostly the differences' round-off), and differs from the identity by O(1)
    assert np.abs(J - fd).max() < 3e-6 and np.abs(J - np.eye(9)).max() > 0.1


def test_points_above_or_too_deep_are_left_alone():
    biped = wt.Biped.default()
    q = _penetrating(biped, 5e-9)
    model = _model(biped, q)
    assert onto_surface(q, biped.gaps(q), *model, held=HELD, arrivals=[TOE_L], depth=2e-9) is None
    assert onto_surface(q, biped.gaps(q), *model, held=HELD, arrivals=[3], depth=1e-5) is None  # heel_l: above
    assert onto_surface(q, biped.gaps(q), *model, held=HELD, arrivals=[], depth=1e-5) is None


def test_the_exact_jacobians_whole_derivative_of_the_move_matches_central_differences():
    """The exact stride Jacobian's derivative of the move (`walktune.stability.sensitivity.plant`'s
    projection: M and the rows change with q too) against central differences of `onto_surface` itself, at a
    point 1e-5 m below the ground (where onto_surface's first-order derivative is visibly off: the dropped
    term scales with the gap) to round-off, and the same move."""
    from walktune.sim.surface import held_rows
    from walktune.stability.sensitivity.plant import functions_for

    biped = wt.Biped.default()
    q = _penetrating(biped, 1e-5)

    def move(qq):
        return onto_surface(qq, biped.gaps(qq), *_model(biped, qq), held=HELD, arrivals=[TOE_L], depth=1e-4)

    h = 1e-6  # toe_l stays 1e-5 m below the ground on both sides (measured: 3.9e-10 off; first order 2.8e-5)
    fd = np.column_stack([(move(q + h * e)[0] - move(q - h * e)[0]) / (2 * h) for e in np.eye(9)])
    q_on, first_order = move(q)
    below, rows = np.zeros(4), np.zeros(10)
    below[TOE_L] = 1.0
    rows[held_rows(HELD) + [TOE_L]] = 1.0
    moved, J = functions_for(biped, "joints").projection(q, below, rows, 0.0)
    assert np.allclose(np.array(moved).ravel(), q_on, rtol=0, atol=1e-15)
    err, dropped = np.abs(np.array(J) - fd).max(), np.abs(first_order - fd).max()
    assert err < 1e-8 and dropped > 100 * err and dropped > 1e-7
