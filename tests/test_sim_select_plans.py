"""The mode selection's cached plans give exactly the numbers of the rules they plan: `violation`
(walktune.sim.modes), `friction_violation` and `slip_options` (walktune.sim.friction) against
straight transcriptions of their documented rules, over every mode of every candidate set (brute
force) and aux vectors with entries on and around the tolerances; `Flow.evaluate` (the trial mode
filled in the kernel's own buffer) against a fill of a copy of p and a kernel call, bit for bit."""
from __future__ import annotations

import math
from itertools import product

import numpy as np
import pytest

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.plant.layout import AUX, FORCE_ROWS
from walktune.plant.mode import Mode, monitored
from walktune.plant.variant import Sliding
from walktune.sim.flow import Flow
from walktune.sim.friction import SLIP_VEL_TOL, friction_violation, slip_options
from walktune.sim.modes import ACC_TOL, ALPHA_TOL, FORCE_TOL, candidate_modes, violation

_FORCE_IDX = np.arange(AUX.slice("lam").start, AUX.slice("lam").stop)[list(FORCE_ROWS)]


def _violation_rule(mode: Mode, cand: int, aux: np.ndarray, resolution: Sliding) -> float:
    """`violation`'s rule, constraint by constraint (its docstring)."""
    force, gdd = aux[_FORCE_IDX].tolist(), aux[AUX.slice("gdd")].tolist()
    alpha, nu = aux[AUX.slice("alpha")].tolist(), aux[AUX.slice("nu")].tolist()
    mon = monitored(mode.act, mode.fwd)
    v = 0.0
    for i in range(6):
        held, sl = mode.act >> i & 1, mode.slide >> i & 1
        if held and sl and resolution == Sliding.QP:
            v += max(0.0, -nu[i] - ALPHA_TOL) + 1e-3 * max(0.0, -alpha[i] - FORCE_TOL)
        elif held and sl:
            v += 0.1 * max(0.0, -alpha[i] - ALPHA_TOL, alpha[i] - 1 - ALPHA_TOL)
        elif held and mon[i]:
            v += max(0.0, (-force[i] - FORCE_TOL) * 1e-3)
        elif not held and cand >> i & 1:
            v += max(0.0, -gdd[i] - ACC_TOL)
    return v


def _on(act: int, foot: int) -> bool:
    return bool(act >> 2 * foot & 0b11)


def _friction_rule(mode: Mode, aux: np.ndarray, mu: float, stuck: np.ndarray | None) -> float:
    """`friction_violation`'s rule, foot by foot (its docstring)."""
    lam, ft = aux[AUX.slice("lam")].tolist(), aux[AUX.slice("f_t")].tolist()
    vt, at = aux[AUX.slice("v_t")].tolist(), aux[AUX.slice("a_t")].tolist()
    at0 = [0.0, 0.0] if stuck is None else stuck[AUX.slice("a_t")].tolist()
    v = 0.0
    for foot in (0, 1):
        if not _on(mode.act, foot):
            continue
        s = mode.slip[foot]
        fn = sum(float(lam[2 * foot + k]) for k in (0, 1) if mode.act >> (2 * foot + k) & 1)
        if s == 0:
            v += max(0.0, abs(vt[foot]) - SLIP_VEL_TOL) + 1e-3 * max(0.0, abs(ft[foot]) - mu * fn - FORCE_TOL)
        elif abs(vt[foot]) <= SLIP_VEL_TOL:
            v += max(0.0, -s * (at[foot] - at0[foot]) - ACC_TOL)
        else:
            v += max(0.0, -s * vt[foot])
    return float(v) if math.isfinite(v) else math.inf


def _slip_rule(mode: Mode, aux: np.ndarray) -> list[Mode]:
    """`slip_options`' rule: per foot on the ground its sign when moving, else stick, then both signs."""
    vt, ft = aux[AUX.slice("v_t")], aux[AUX.slice("f_t")]
    per_foot: list[tuple[int, ...]] = []
    for foot in (0, 1):
        if not _on(mode.act, foot):
            per_foot.append((0,))
        elif abs(vt[foot]) > SLIP_VEL_TOL:
            per_foot.append((1 if vt[foot] >= 0 else -1,))
        else:
            s = -(1 if ft[foot] >= 0 else -1)
            per_foot.append((0, s, -s))
    return [Mode(mode.act, mode.slide, mode.fwd, (c[0], c[1])) for c in product(*per_foot)]


def _auxes(n: int, seed: int) -> list[np.ndarray]:
    """Aux vectors whose entries sit on, just beside and far from the rules' tolerances and bounds."""
    rng = np.random.default_rng(seed)
    edges = np.array([0.0, -0.0, ALPHA_TOL, -ALPHA_TOL, ACC_TOL, -ACC_TOL, 1.0, 1.0 + ALPHA_TOL, 1.0 + 2 * ALPHA_TOL,
                      SLIP_VEL_TOL, -SLIP_VEL_TOL, 2 * SLIP_VEL_TOL, -2e-6, FORCE_TOL, 1e-3, -1e-3])
    out = []
    for _ in range(n):
        aux = rng.normal(0.0, 1.0, AUX.size) * 10.0 ** rng.integers(-9, 3, AUX.size)
        pick = rng.random(AUX.size) < 0.3
        aux[pick] = rng.choice(edges, int(pick.sum()))
        out.append(aux)
    return out


@pytest.mark.parametrize("resolution", [Sliding.QP, Sliding.BLEND])
def test_violation_plans_give_the_rules_numbers_for_every_mode(resolution):
    auxes = _auxes(12, 1)
    zero = positive = 0
    for cand in range(64):
        for fwd in range(4):
            for mode in candidate_modes(cand, sliding=True, max_sliding=6, fwd=fwd):
                for aux in auxes:
                    v = violation(mode, cand, aux, resolution)
                    assert v == _violation_rule(mode, cand, aux, resolution)
                    zero, positive = zero + (v == 0.0), positive + (v > 0.0)
    assert zero > 1000 and positive > 1000  # consistent and inconsistent modes both among them


def test_friction_plans_give_the_rules_numbers_for_every_slip():
    auxes = _auxes(40, 2)
    zero = positive = 0
    for act in range(64):
        for slip in product((0, 1, -1), repeat=2):
            mode = Mode(act, 0, 0b11, slip)
            for aux, stuck in zip(auxes, [None] + auxes[:-1]):
                for mu in (0.3, 0.8, math.inf):
                    got, want = friction_violation(mode, aux, mu, stuck), _friction_rule(mode, aux, mu, stuck)
                    assert got == want
                    zero, positive = zero + (got == 0.0), positive + (got > 0.0)
    assert zero > 1000 and positive > 1000


def test_slip_options_are_the_rules_modes_in_its_order():
    for act in range(64):
        for aux in _auxes(20, 3):
            mode = Mode(act, act & 0b110000, 0b10)
            assert slip_options(mode, aux) == _slip_rule(mode, aux)


@pytest.fixture(scope="module")
def flow():
    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(resolve_gains_path("tuned_efficient"))
    return Flow(biped, gains, actuation="joints", slope=0.0, baumgarte=100.0, h_min=0.8, blend_states=True, err=None,
                sliding="qp")


def test_evaluate_in_the_kernels_buffer_is_a_fill_of_a_copy_bit_for_bit(flow):
    """Every trial mode of the four foot points and both knees, at fresh states (the geometry the fill
    needs is evaluated inside it, in the same kernel when the current mode's variant is the trial's)."""
    rng = np.random.default_rng(4)
    q = np.asarray(wt.initial_state("fig4"), float)
    for k in range(6):
        flow.set_mode(Mode([0, 0b1111, 0b0011, 0b111100, 0b1100, 0b010011][k], 0, k % 4), np.r_[q, np.zeros(9)])
        p_mode = flow.p.copy()
        for mode in list(candidate_modes(0b111111, sliding=True, max_sliding=2, fwd=k % 4))[::7]:
            x = np.r_[q + rng.normal(0, 0.01, 9), rng.normal(0, 0.5, 9)]
            g, aux = flow.evaluate(x, mode)
            p = flow.p.copy()
            flow.fill(p, mode, x)
            ref = flow._run("eval", flow.variant_of(mode.slide), x, p)
            assert np.array_equal(g, ref.res[1]) and np.array_equal(aux, ref.res[2])
            assert np.array_equal(flow.p, p_mode)  # the trial leaves the flow's own p alone
