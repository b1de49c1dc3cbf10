"""What a sampled controller can run: the compiled driver's pipeline of
delayed torques holds at most MAX_PIPELINE samples (`walktune.sim.sampled`,
`driver.c`'s FIFO), so a profile's sampling rate and sensing delay are
checked here, when the profile is loaded."""
from __future__ import annotations

import math

from walktune.ground.terrain import PROFILED_KINDS

__all__ = ["MAX_PIPELINE", "ON_PROFILE", "WITH_MODEL_ERROR", "sampled_world_problem", "sampling_problem"]

#: the most samples in flight (delay / period + 2): the FIFO's room
MAX_PIPELINE = 4096
#: where a sampled controller (or noisy sensors: `RobotProfile.sampled`) is not simulated yet, as
#: `walktune.sim.rollout` refuses it and the commands, studies and libraries say before they run anything
ON_PROFILE = ("a sampled controller (or noisy sensors) on terrain {terrain!r} is not simulated yet (its controller's"
              " model is of the straight ground line): use a profile without sampling, or flat / slope:DEG ground")
WITH_MODEL_ERROR = ("a sampled controller (or noisy sensors) with a wrong controller model (a model-error draw) is"
                    " not simulated: use a profile without sampling, or no model error")


def sampling_problem(rate: float, delay: float) -> str | None:
    """Why a rate (Hz) and delay (s) cannot run (a pipeline longer than MAX_PIPELINE), or None."""
    if math.isinf(rate):
        return "a sensing delay needs a finite controller rate (sampling.rate)" if delay > 0 else None
    if delay * rate + 2 > MAX_PIPELINE:
        return (f"a delay of {delay:g} s at {rate:g} Hz keeps {delay * rate:.0f} samples in flight, more than "
                f"{MAX_PIPELINE - 2}")
    return None


def sampled_world_problem(*, terrain: str | None = None, model_error: bool = False) -> str | None:
    """Why a sampled controller (or noisy sensors) cannot run with a wrong controller model (`model_error`)
    or on `terrain` (a spec, its seed= optional: a profiled family), or None (`RobotProfile.sampled_problem`)."""
    if model_error:
        return WITH_MODEL_ERROR
    if terrain is not None and terrain.partition(":")[0].strip().lower() in PROFILED_KINDS:
        return ON_PROFILE.format(terrain=terrain)
    return None
