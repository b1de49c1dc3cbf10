"""`Flow.trials` (walktune.sim.flow.TrialEvaluations): one selection's trial modes evaluated with what they
share written once give `Flow.evaluate`'s numbers bit for bit, in any order of the trial modes (their
anchor patterns alternating), with friction (slip signs in the current and the trial modes) and without,
and after another evaluation or a new mode of the flow in between."""
from __future__ import annotations

import numpy as np
import pytest

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.plant.mode import Mode
from walktune.sim.flow import Flow
from walktune.sim.modes import candidate_modes


def _flow(friction):
    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(resolve_gains_path("tuned_efficient"))
    return Flow(biped, gains, actuation="joints", slope=0.0, baumgarte=100.0, h_min=0.8, blend_states=True, err=None,
                sliding="qp", friction=friction)


def _trial_modes(rng, fwd, friction):
    """Every mode of the six constraints (up to two sliding), with random slip signs of the feet on the ground
    under friction, shuffled."""
    modes = []
    for m in candidate_modes(0b111111, sliding=True, max_sliding=2, fwd=fwd):
        slip = tuple(int(rng.integers(-1, 2)) if friction and m.act >> 2 * f & 0b11 else 0 for f in (0, 1))
        modes.append(m.with_slip(slip))
    rng.shuffle(modes)
    return modes


@pytest.mark.parametrize("friction", [0.8, float("inf")])
def test_trial_evaluations_are_flow_evaluate_bit_for_bit(friction):
    flow = _flow(friction)
    fric = friction != float("inf")
    rng = np.random.default_rng(7)
    q = np.asarray(wt.initial_state("fig4"), float)
    currents = [Mode(0b1111, 0, 0b11, (0, 0)), Mode(0b0011, 0, 0b01, (1, 0) if fric else (0, 0)),
                Mode(0b111100, 0, 0b10, (0, -1) if fric else (0, 0)), Mode(0b010011, 0, 0b00, (0, 0))]
    checked = 0
    for current in currents:
        flow.set_mode(current, np.r_[q, np.zeros(9)])
        x = np.r_[q + rng.normal(0, 0.01, 9), rng.normal(0, 0.5, 9)]
        other = np.r_[q + rng.normal(0, 0.01, 9), rng.normal(0, 0.5, 9)]
        modes = _trial_modes(rng, current.fwd, fric)[:60]
        trials = flow.trials(x)
        got = []
        for i, mode in enumerate(modes):
            got.append(trials(x, mode))
            if i == 20:
                flow.evaluate(other, modes[0])  # another evaluation writes the kernels' buffers in between
            if i == 40:
                trials(other, modes[1])  # another state: Flow.evaluate itself
        want = [flow.evaluate(x, mode) for mode in modes]
        for (g, aux), (g_ref, aux_ref) in zip(got, want):
            assert np.array_equal(g, g_ref, equal_nan=True) and np.array_equal(aux, aux_ref, equal_nan=True)
            checked += 1
        # a new mode of the flow between two trials: the buffers are written again from its p
        trials = flow.trials(x)
        trials(x, modes[2])
        flow.set_mode(modes[3].with_slip((0, 0)), x)
        for mode in modes[4:12]:
            g, aux = trials(x, mode)
            g_ref, aux_ref = flow.evaluate(x, mode)
            assert np.array_equal(g, g_ref, equal_nan=True) and np.array_equal(aux, aux_ref, equal_nan=True)
    assert checked == 240
