"""A randomised family of a study scenario, and its scores `fall_rate` and `steps_walked`.

A scenario with ``family:`` is walked as `episodes` episodes
(`walktune.robustness.episodes`) from a walking start, the trial's gait
settled on flat ground from the scenario's initial state
(`walktune.robustness.start`; a gait that does not walk there from rest
fails every episode at 0 steps, cause 'no walking start'), each
until it falls or has taken `max_steps` steps, each on its own draw of
the family's randomness: the terrain (a terrain spec, each episode its own
draw), the robot profile's sensor noise, the paper's model error (Fig. 12,
relative sigma) and the timing of a push (uniform in a window). The draws
come from the family's own `seed` only (episode i: SeedSequence(seed)'s
child i), never from the trial: every trial meets the same draws (common
random numbers), so the difference between two trials is the gains'.

Scores, over the episodes of every family scenario of the study together:

- fall_rate: falls per attempted step, F / N (the maximum-likelihood rate
  of the censored episodes, `walktune.robustness.estimator`); 0 when
  nothing fell;
- steps_walked: the mean completed steps per episode (max_steps when none
  fell).

Early stop (``early_stop: true``, with a constraint fall_rate max: or
steps_walked min:): the episodes run one after the other, and stop as soon
as the bound cannot be met any more even if every episode left walked
max_steps without a fall, as the model-error screen does
(`walktune.tuning.model_error_score`). The episodes not run then count as
falls at their first step (fall_rate) and as 0 steps (steps_walked): worse
than the full run would score, so the trial is infeasible exactly when the
full run would be.

Study file layout (`walktune.tuning.spec`)::

    scenarios:
      - initial: fig4
        duration: 10            # the scenario's own rollout (the other scores)
        family:
          episodes: 8           # >= 1
          max_steps: 100        # K, >= 1
          seed: 0               # the common draws
          terrain: flat         # a terrain spec (default flat)
          robot: human_scale    # a robot profile (default: the study's robot:)
          model_error: 0.1      # relative sigma (default 0)
          push: {force: 150, duration: 0.2, window: [2, 8]}   # N, s, s (optional)
          early_stop: true      # (default false)

With a test double's rollout that brings a stand-in walker
(`walktune.testing.fake.FakeRollout.stand_in_walker`: a Bernoulli walker
whose fall chance per step is 0.001 + 0.5 (1 - survival) of the scenario's
own rollout), the episodes are walked by it, so the scores follow the fake
landscape.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from walktune import interrupt
from walktune.errors import RolloutError
from walktune.robustness.episodes import make_episodes, walk

__all__ = ["FAMILY_KEYS", "FAMILY_SCORES", "Family", "family_scores"]

#: The scores of the families (computed only when a study names them).
FAMILY_SCORES = ("fall_rate", "steps_walked")
#: The keys of a scenario's family: in a study file.
FAMILY_KEYS = ("episodes", "max_steps", "seed", "terrain", "robot", "model_error", "push", "early_stop")


@dataclass(frozen=True)
class Family:
    """A scenario's randomised family (module docstring). episodes; max_steps:
    K, steps; seed; terrain: a terrain spec; robot: a profile's name or file,
    or None; model_error: relative sigma of Fig. 12's draw (0: none);
    push_force: N (+ forward; 0: no push); push_duration: s; push_window:
    (earliest, latest) start, s; early_stop."""

    episodes: int
    max_steps: int
    seed: int = 0
    terrain: str = "flat"
    robot: str | None = None
    model_error: float = 0.0
    push_force: float = 0.0
    push_duration: float = 0.2
    push_window: tuple[float, float] = (0.0, 0.0)
    early_stop: bool = False

    def to_dict(self) -> dict[str, Any]:
        """The study file's layout (the defaults left out)."""
        out: dict[str, Any] = {"episodes": self.episodes, "max_steps": self.max_steps, "seed": self.seed}
        if self.terrain != "flat":
            out["terrain"] = self.terrain
        if self.robot is not None:
            out["robot"] = self.robot
        if self.model_error:
            out["model_error"] = self.model_error
        if self.push_force:
            out["push"] = {"force": self.push_force, "duration": self.push_duration,
                           "window": list(self.push_window)}
        if self.early_stop:
            out["early_stop"] = True
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Family:
        """The inverse of `to_dict` (already validated data: a study's identity)."""
        push = data.get("push") or {}
        return cls(episodes=int(data["episodes"]), max_steps=int(data["max_steps"]), seed=int(data.get("seed", 0)),
                   terrain=str(data.get("terrain", "flat")), robot=data.get("robot"),
                   model_error=float(data.get("model_error", 0.0)), push_force=float(push.get("force", 0.0)),
                   push_duration=float(push.get("duration", 0.2)),
                   push_window=tuple(float(x) for x in push.get("window", (0.0, 0.0))),  # type: ignore[arg-type]
                   early_stop=bool(data.get("early_stop", False)))

    def episodes_of(self, gains: Any, *, initial: str, actuation: str) -> list[Any]:
        """The family's episodes of `gains` (the same draws for every gain set)."""
        return make_episodes(gains=gains, initial=initial, episodes=self.episodes, max_steps=self.max_steps,
                             seed=self.seed, actuation=actuation, terrain=self.terrain, robot=self.robot,
                             model_sigma=self.model_error, push_force=self.push_force,
                             push_duration=self.push_duration, push_window=self.push_window)


def family_scores(gains: Any, scenarios: Sequence[Any], rows: Sequence[Mapping[str, Any]], *, actuation: str,
                  stand_in: Any = None, walker: Any = None, fall_rate_max: float | None = None,
                  steps_walked_min: float | None = None) -> dict[str, float]:
    """fall_rate and steps_walked of `gains` over the families of
    `scenarios` (those with a family; rows: their metrics rows, the same
    order) (module docstring). walker: the episodes' walker (None: the real
    simulator); stand_in: row -> walker, a test double's stand-in walker
    for a scenario's metrics row (`walktune.testing.fake.FakeRollout.stand_in_walker`), or None; fall_rate_max,
    steps_walked_min: the bounds an early stop looks at (None: not
    looked at; only for families with early_stop)."""
    plan = []
    for sc, row in zip(scenarios, rows):
        if sc.family is None:
            continue
        run = walker if stand_in is None else stand_in(row)
        plan.append((sc, run or walk, sc.family.episodes_of(gains, initial=sc.initial,
                                                            actuation=sc.actuation or actuation)))
    total = sum(len(eps) for _, _, eps in plan)
    if not total:
        raise ValueError("fall_rate / steps_walked: no scenario has a family")
    k_of = {id(ep): sc.family.max_steps for sc, _, eps in plan for ep in eps}
    steps = falls = done = 0
    left_k = sum(k_of.values())
    stopped = False
    for sc, run, eps in plan:
        for ep in eps:
            interrupt.check()
            result = run(ep)
            if result.cause.startswith("error"):
                raise RolloutError(f"scenario {sc.name}: family episode {ep.index} raised: {result.cause}")
            steps += result.steps
            falls += result.fell
            done += 1
            left_k -= k_of[id(ep)]
            if sc.family.early_stop and _hopeless(steps, falls, done, total, left_k, fall_rate_max,
                                                  steps_walked_min):
                stopped = True
                break
        if stopped:
            break
    left = total - done  # not run: a fall at the first step each, 0 steps
    return {"fall_rate": (falls + left) / (steps + falls + left), "steps_walked": steps / total}


def _hopeless(steps: int, falls: int, done: int, total: int, left_k: int, fall_rate_max: float | None,
              steps_walked_min: float | None) -> bool:
    """True when a bound cannot be met even if every episode left walks all its steps without a fall."""
    best_rate = falls / (steps + falls + left_k) if steps + falls + left_k else 0.0
    if fall_rate_max is not None and best_rate > fall_rate_max + 1e-12:
        return True
    best_steps = (steps + left_k) / total
    return steps_walked_min is not None and best_steps < steps_walked_min - 1e-12
