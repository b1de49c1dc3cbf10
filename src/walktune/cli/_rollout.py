"""The one rollout of the run arguments (`RunInputs`) that `walktune simulate` and `walktune animate` share."""
from __future__ import annotations

import logging

import walktune as wt
from walktune.cli._common import RunInputs

log = logging.getLogger(__name__)


def rollout(inputs: RunInputs):
    """Simulate the validated inputs; returns (biped, RolloutResult)."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    import numpy as np

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.sim.result import Push

    biped = wt.Biped.from_yaml(inputs.biped_path) if inputs.biped_path else wt.Biped.default()
    spec = inputs.initial
    q0 = np.asarray(spec.q, dtype=float) if inputs.from_file else np.asarray(wt.initial_state(spec.name), dtype=float)
    kwargs = {"touching": spec.contact} if spec.contact else {}
    log.info("simulating %s from %s for %g s", inputs.gains_path, spec.name, inputs.duration)
    result = wt.simulate(
        biped,
        inputs.gains,
        q0,
        qdot0=np.asarray(spec.qdot, dtype=float),
        duration=inputs.duration,
        terrain=inputs.terrain,
        actuation=inputs.actuation,
        pushes=tuple(Push(*p) for p in inputs.pushes),
        dt=inputs.dt,
        robot=inputs.robot,
        seed=inputs.seed,
        friction=inputs.friction,
        **kwargs,
    )
    return biped, result
