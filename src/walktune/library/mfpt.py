"""The library's MFPT check: the mean first-passage time of a candidate's gait on randomised episodes.

`check_mfpt` runs the `verify.mfpt` block's episodes
(`walktune.robustness.episodes.make_episodes` / `run_episodes`: each from
the walking start settled from `initial`, on its own draw of the terrain,
under the library's robot profile, until it falls or has taken max_steps
steps) and condenses them with `walktune.robustness.estimator.estimate_fall_rate`
(Byl & Tedrake 2009): the fall rate per attempted step F / N, the MFPT
N / F steps and its one-sided 95 % lower bound (Clopper-Pearson). The check
passes when that lower bound reaches min_lower95 (when the file gives one;
otherwise it is measured and recorded only, and passes). An episode that
raised is not physics: the check raises `RolloutError` naming it, never
counting it as a fall. The figures are plain JSON numbers (an unbounded
MFPT, nothing fell, is None).
"""
from __future__ import annotations

from typing import Any

from walktune.errors import RolloutError
from walktune.library.check_result import CheckResult
from walktune.library.spec import MfptCheck
from walktune.robustness.episodes import Walker, make_episodes, run_episodes
from walktune.robustness.estimator import estimate_fall_rate

__all__ = ["MFPT_FIGURES", "check_mfpt", "mfpt_line"]

#: The figures of the check that an entry records beside its measured ones (steps, steps, falls per step).
MFPT_FIGURES = ("mfpt", "mfpt_lower95", "fall_rate")


def check_mfpt(gains: Any, check: MfptCheck, *, actuation: str, robot: str | None = None, workers: int = 1,
               walker: Walker | None = None) -> Any:
    """The MFPT check of `gains` (module docstring): a `CheckResult` named
    'mfpt' whose figures are the estimate's (`FallRate.as_dict`) plus the
    settings. robot: the profile's packaged name or file (None: the paper's
    world); workers: processes when the check names none; walker: the
    episodes' walker (None: the simulator; a test double's otherwise)."""
    episodes = make_episodes(gains=gains, initial=check.initial, episodes=check.episodes, max_steps=check.max_steps,
                             seed=check.seed, actuation=actuation, terrain=check.terrain, robot=robot)
    results = sorted(run_episodes(episodes, workers=check.workers or workers, walker=walker), key=lambda r: r.index)
    errors = [r for r in results if r.cause.startswith("error")]
    if errors:
        raise RolloutError(f"mfpt check: episode {errors[0].index} raised: {errors[0].cause}")
    est = estimate_fall_rate([r.steps for r in results], [r.fell for r in results])
    figures: dict[str, Any] = {**est.as_dict(), "max_steps": check.max_steps, "terrain": check.terrain,
                               "seed": check.seed, "initial": check.initial, "robot": robot}
    figures.pop("interval")
    need = check.min_lower95
    passed = need is None or est.mfpt_lower95 >= need
    summary = mfpt_line(figures) + ("" if need is None else f" (>= {need:g} steps needed)")
    return CheckResult("mfpt", passed, summary, figures)


def mfpt_line(figures: dict[str, Any]) -> str:
    """'MFPT 812 steps (95 % lower bound 402), fall rate 0.00123 per step: 3 falls in 20 episodes of at most
    100 steps on TERRAIN' from a check's figures."""
    def num(x: Any) -> str:
        return "unbounded" if x is None else f"{x:.4g}"

    return (f"MFPT {num(figures['mfpt'])} steps (95 % lower bound {num(figures['mfpt_lower95'])}), fall rate"
            f" {num(figures['fall_rate'])} per step: {figures['falls']} falls in {figures['episodes']} episodes of"
            f" at most {figures['max_steps']} steps on {figures['terrain']}")
