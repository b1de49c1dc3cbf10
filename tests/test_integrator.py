"""The embedded pairs' tableaus (walktune.codegen.integrator): their order
conditions in exact rationals, for every rooted tree up to each solution's
order (Butcher's conditions b . Phi(t) = 1 / gamma(t)), and the tables as
scipy's RK45 and RK23 have them."""
from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate._ivp.rk import RK23, RK45

from walktune.codegen import integrator as I

PAIRS = {"dormand_prince": I.DORMAND_PRINCE, "bogacki_shampine": I.BOGACKI_SHAMPINE}


def _grow(tree):
    """Every tree with one more node than `tree` (a tree: the sorted tuple of its root's subtrees)."""
    out = [tuple(sorted((*tree, ())))]
    for i, child in enumerate(tree):
        for bigger in _grow(child):
            out.append(tuple(sorted((*tree[:i], bigger, *tree[i + 1:]))))
    return out


def trees(order):
    """The rooted trees with `order` nodes, by brute force: a leaf added at every node of every smaller tree."""
    level = {()}
    for _ in range(order - 1):
        level = {t for tree in level for t in _grow(tree)}
    return sorted(level)


def _size(tree):
    return 1 + sum(_size(u) for u in tree)


def _gamma(tree):
    g = _size(tree)
    for u in tree:
        g *= _gamma(u)
    return g


def _phi(tree, A):
    """The stages' elementary weights of `tree` (s,): prod over the root's subtrees u of A . Phi(u)."""
    v = [Fraction(1)] * len(A)
    for u in tree:
        w = _phi(u, A)
        v = [vi * sum(aij * wj for aij, wj in zip(row, w, strict=True)) for vi, row in zip(v, A, strict=True)]
    return v


def _full(pair):
    """The pair's s x s stage matrix: its rows 0 .. s - 2, and the last row b (FSAL)."""
    s = pair.stages
    rows = [*pair.a, pair.b]
    return [[*row, *[Fraction(0)] * (s - len(row))] for row in rows]


def _conditions(weights, A, order):
    """Whether b . Phi(t) = 1 / gamma(t) for every tree t of exactly `order` nodes."""
    w = [*weights, *[Fraction(0)] * (len(A) - len(weights))]
    return [sum(wi * pi for wi, pi in zip(w, _phi(t, A), strict=True)) == Fraction(1, _gamma(t)) for t in trees(order)]


def test_the_trees_are_all_rooted_trees():
    # 1, 1, 2, 4, 9, 20 rooted trees of 1 .. 6 nodes (OEIS A000081)
    assert [len(trees(n)) for n in range(1, 7)] == [1, 1, 2, 4, 9, 20]


@pytest.mark.parametrize("name", PAIRS)
def test_each_pair_has_its_orders(name):
    """b meets every condition up to the pair's order p, b_hat every one up to p - 1 and not all of order p
    (a genuine error estimate); the nodes are the stage matrix's row sums; FSAL: c_s = 1 and the last
    stage's weight in z_next is 0."""
    pair = PAIRS[name]
    A = _full(pair)
    s, p = pair.stages, pair.order
    assert len(pair.c) == len(A) == len(pair.b_hat) == s and len(pair.b) == s - 1
    assert [len(row) for row in pair.a] == list(range(s - 1))
    assert all(ci == sum(row) for ci, row in zip(pair.c, A, strict=True))
    assert pair.c[-1] == 1
    for q in range(1, p + 1):
        assert all(_conditions(pair.b, A, q)), (name, "b", q)
    for q in range(1, p):
        assert all(_conditions(pair.b_hat, A, q)), (name, "b_hat", q)
    assert not all(_conditions(pair.b_hat, A, p))
    assert not all(_conditions(pair.b, A, p + 1))  # and not one order more
    # the error weights: b - b_hat up to the sign; they sum to 0 (both solutions are consistent)
    assert [pair.error_sign * e for e in pair.e] == [bj - bh for bj, bh in zip((*pair.b, 0), pair.b_hat, strict=True)]
    assert sum(pair.e) == 0


def test_the_float_tables_are_the_tableaus_rounded_once():
    for pair, (A, B, C, E) in ((I.DORMAND_PRINCE, (I.DP_A, I.DP_B, I.DP_C, I.DP_E)),
                               (I.BOGACKI_SHAMPINE, (I.BS_A, I.BS_B, I.BS_C, I.BS_E))):
        assert A == tuple(tuple(float(v) for v in row) for row in pair.a)
        assert (B, C, E) == tuple(tuple(float(v) for v in row) for row in (pair.b, pair.c, pair.e))


def test_the_bogacki_shampine_tables_are_scipys():
    A = np.zeros((3, 3))
    for i, row in enumerate(I.BS_A):
        A[i, :len(row)] = row
    assert np.array_equal(A, RK23.A)
    assert np.array_equal(I.BS_B, RK23.B)
    assert np.array_equal(I.BS_C[:3], RK23.C)
    assert np.array_equal(I.BS_E, -RK23.E)  # b - b_hat; scipy's is b_hat - b (the driver's norm squares it)
    assert np.array_equal(I.DP_E, RK45.E)
