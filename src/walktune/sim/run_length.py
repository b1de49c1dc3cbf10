"""How long a run may be: bounds on the simulated time and the step, checked before a run starts.

A rollout records its whole trajectory (time, state, work integrals, aux:
SAMPLE_BYTES per sample), and the buffers are sized from duration / dt
when it starts, so a run of 1e5 s asked numpy for 27 GiB and a study with
``duration: 1e9`` failed every trial with a MemoryError. The bounds below
are far beyond any real use (the paper's runs are 10-25 s) and are checked
before any work, with a one-line error; the recording itself is kept whole,
because the metrics (speed and cost of transport over their window, the
stride spread, the events) are read off it.
"""
from __future__ import annotations

import math

from walktune.plant.layout import AUX, NX

__all__ = ["MAX_DURATION", "MAX_SAMPLES", "MIN_DT", "SAMPLE_BYTES", "run_length_problem"]

#: s: the longest simulated run (half an hour of walking, 70 times the
#: longest run walktune makes itself, the 25 s push checks)
MAX_DURATION = 1800.0
#: s: the smallest fixed RK4 step (the simulator halves a diverging step
#: down to 5e-4 s; its default is 2e-3 s)
MIN_DT = 1e-5
#: bytes of one recorded sample: t, the state and its 3 work entries, the
#: aux entries, the mode's two words (`walktune.sim.samples.Samples`)
SAMPLE_BYTES = 8 * (1 + NX + 3 + AUX.size + 2)
#: the most samples a run records (duration / dt): about 900 MB
MAX_SAMPLES = 1_000_000


def run_length_problem(duration: float, dt: float | None = None) -> str | None:
    """What is wrong with a run of `duration` s at the fixed step `dt` s
    (None: the adaptive integrator, whose buffers start at duration / 2 ms),
    or None when it is within the bounds above."""
    if not (math.isfinite(duration) and duration > 0):
        return f"duration {duration!r} s: expected a positive number of seconds"
    if duration > MAX_DURATION:
        return (f"duration {duration:g} s: longer than walktune simulates (at most {MAX_DURATION:g} s of"
                " simulated time; the paper's runs are 10-25 s)")
    if dt is None:
        return None
    if not (math.isfinite(dt) and dt > 0):
        return f"step {dt!r} s: expected a positive number of seconds"
    if dt < MIN_DT:
        return f"step {dt:g} s: smaller than walktune integrates (at least {MIN_DT:g} s; the default is 2 ms)"
    samples = duration / dt
    if samples > MAX_SAMPLES:
        return (f"{samples:.3g} steps of {dt:g} s over {duration:g} s, more than a run records (at most"
                f" {MAX_SAMPLES}, about {MAX_SAMPLES * SAMPLE_BYTES / 2 ** 20:.0f} MiB): a larger step or a"
                " shorter run")
    return None
