"""A fast, deterministic stand-in for the simulator: a TESTING HOOK only.

`fake_rollout` (a `FakeRollout`) is called as
`walktune.tuning.evaluate.simulate_rollout` is and returns a `RolloutResult` in microseconds, computed from a few entries
of the gain table by smooth closed-form expressions. It is not physics: it
gives the tuning tests (and the CLI, through `walktune.testing.cli`) a
landscape with a walking region, falling regions (a fall scored by how long
it lasted), a region where the integrator diverges, push scenarios that only
robust gains survive, and a speed / cost-of-transport trade-off.

Landscape, with k = k_d2@1 (N m/rad, stance hip stiffness), thl = th_l@1
(deg), thb = th_b (deg), averaged over the legs:
- margin m = 1 - ((k - 700)/250)^2 - ((thl - 68)/10)^2 - ((thb - 87.5)/6)^2;
  m < 0 falls at t = duration * (0.2 + 0.7 * exp(4 m)); a push of impulse
  |F| dt > 80 m N s falls 0.5 s after the push starts;
- k > 1150 diverges (status 'diverged' at t = 0.1 duration);
- speed = 0.65 + 0.3 (k - 700)/200 + 0.01 (thb - 87.5) (+0.1 in `ideal`
  mode, +0.02 from fig5, -0.02 from fig6, -0.03 per degree of slope);
- cot_positive = 0.15 + 0.4 (speed - 0.6)^2 + 0.05 (1 - m) + 1e-5 * (sum of
  all stiffnesses and dampings), so every gain moves it a little.

Its expensive scores are stand-ins too (`FakeRollout.stand_in_scores`, the
`walktune.tuning.evaluate.StandInScores` protocol), from the stability
scenario's metrics row: floquet_max = 0.2 + stride_spread, gsn = 1 + 10
stride_spread, push_margin = 200 survival (both directions), basin =
survival, and the stability package's penalties when it did not walk;
model_error = survival when it walked, else 0. `RecordingFakeRollout` is the
same landscape, and records which rollouts and stand-ins a scoring asked for.
"""
from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from walktune import interrupt
from walktune.controller import gain_layout as GL
from walktune.sim.result import RolloutResult
from walktune.stability.scores import penalties
from walktune.plant.variant import Actuation
from walktune.testing.bernoulli import BernoulliWalker

__all__ = ["FakeRollout", "RecordingFakeRollout", "fake_margin", "fake_rollout", "slowed_fake_rollout"]

_INITIAL_SPEED = {"fig4": 0.0, "fig5": 0.02, "fig6": -0.02}


def _entries(gains: Any) -> tuple[float, float, float, float]:
    table = gains.leg_table()  # (2 legs, 4 states, 8 columns of gain_layout), SI and rad
    k = float(table[:, 0, GL.K_HIP].mean())
    thl = math.degrees(float(table[:, 0, GL.TH_L].mean()))
    thb = math.degrees(float(gains.th_b))
    spread = float(table[:, :, GL.K_HIP:GL.B_ANKLE + 1].sum()) + float(gains.k_torso) + float(gains.b_torso)
    return k, thl, thb, spread


def fake_margin(gains: Any) -> float:
    """The fake landscape's walking margin m (> 0 walks without pushes)."""
    k, thl, thb, _ = _entries(gains)
    return 1.0 - ((k - 700.0) / 250.0) ** 2 - ((thl - 68.0) / 10.0) ** 2 - ((thb - 87.5) / 6.0) ** 2


@dataclass(frozen=True)
class FakeRollout:
    """The fake landscape as an injectable rollout (module docstring),
    picklable, so a study hands it to its worker processes. delay: s of wall
    time each rollout takes, spent in 10 ms steps that check
    `walktune.interrupt` as the simulator's loop does (for the tests that
    send real signals to real processes); 0: none."""

    delay: float = 0.0

    def __call__(self, biped: Any, gains: Any, scenario: Any, actuation: str, /) -> RolloutResult:
        end = time.monotonic() + self.delay
        while time.monotonic() < end:
            interrupt.check()
            time.sleep(0.01)
        return _fake_result(gains, scenario, actuation)

    def stand_in_scores(self, row: Mapping[str, Any], names: Sequence[str]) -> dict[str, float]:
        """The stand-ins of the expensive scores `names` (module docstring) from a scenario's metrics row."""
        out = {}
        if "model_error" in names:
            out["model_error"] = float(row["survival"]) if row["walked"] else 0.0
        names = [n for n in names if n != "model_error"]
        if not row["walked"] or row.get("stride_spread") is None:
            return {**penalties(names), **out}
        spread, surv = row["stride_spread"], row["survival"]
        table = {"floquet_max": 0.2 + spread, "gsn": 1.0 + 10 * spread, "push_margin": 200.0 * surv, "basin": surv}
        out.update({n: table[n] for n in names})
        if "push_margin" in names:
            out.update(push_forward=200.0 * surv, push_backward=200.0 * surv)
        return out

    def stand_in_walker(self, row: Mapping[str, Any]) -> BernoulliWalker:
        """The walker of a study family's episodes (`walktune.tuning.family`) for a scenario's metrics row:
        a Bernoulli walker whose fall chance per step is 0.001 + 0.5 (1 - survival), so that the family's
        scores follow the fake landscape."""
        return BernoulliWalker(0.001 + 0.5 * (1.0 - float(row["survival"])))


@dataclass(frozen=True)
class RecordingFakeRollout(FakeRollout):
    """`FakeRollout` that records, in order, what a scoring asked of it: ("rollout", scenario name),
    ("stand_in_scores", names) for the stability scenario's expensive scores, ("stand_in_walker",) for a
    family's walker; for the tests of which scores are computed (in this process only)."""

    calls: list[tuple[Any, ...]] = field(default_factory=list, compare=False)

    def __call__(self, biped: Any, gains: Any, scenario: Any, actuation: str, /) -> RolloutResult:
        self.calls.append(("rollout", scenario.name))
        return super().__call__(biped, gains, scenario, actuation)

    def stand_in_scores(self, row: Mapping[str, Any], names: Sequence[str]) -> dict[str, float]:
        self.calls.append(("stand_in_scores", tuple(names)))
        return super().stand_in_scores(row, names)

    def stand_in_walker(self, row: Mapping[str, Any]) -> BernoulliWalker:
        self.calls.append(("stand_in_walker",))
        return super().stand_in_walker(row)


#: The fake rollout without delay.
fake_rollout = FakeRollout()


def slowed_fake_rollout(delay: float) -> FakeRollout:
    """`fake_rollout` taking `delay` s of wall time per rollout (`FakeRollout.delay`)."""
    return FakeRollout(float(delay))


def _fake_result(gains: Any, scenario: Any, actuation: str) -> RolloutResult:
    """A RolloutResult from closed-form expressions of the gains (module
    docstring); scenario: a `walktune.tuning.evaluate.Scenario`."""
    k, thl, thb, spread = _entries(gains)
    m = fake_margin(gains)
    duration = scenario.duration
    t_end, status, reason = duration, "walking", "walked the whole duration"
    if k > 1150.0:
        t_end, status, reason = 0.1 * duration, "diverged", f"fake divergence (k_d2@1 = {k:g} > 1150)"
    elif m < 0:
        t_end, status, reason = duration * (0.2 + 0.7 * math.exp(4.0 * m)), "fell", "fake fall (margin < 0)"
    for push in scenario.pushes if status != "diverged" else ():
        if abs(push.fx) * push.duration > 80.0 * m and push.t_start + 0.5 < t_end:
            t_end, status, reason = push.t_start + 0.5, "fell", f"fake fall after the {push.fx:+g} N push"
    speed = 0.65 + 0.3 * (k - 700.0) / 200.0 + 0.01 * (thb - 87.5)
    speed += (0.1 if actuation == Actuation.IDEAL else 0.0) + _INITIAL_SPEED.get(scenario.initial, 0.0)
    speed -= 0.03 * scenario.slope_deg
    if status == "walking" and speed < 0.2:
        status, reason = "stalled", "fake stall (speed < 0.2 m/s)"
    cot = 0.15 + 0.4 * (speed - 0.6) ** 2 + 0.05 * (1.0 - m) + 1e-5 * spread
    walking = status == "walking"

    n = max(2, int(t_end * 50) + 1)
    t = np.linspace(0.0, t_end, n)
    vx = speed * (1.0 - np.exp(-t)) + 0.05 * np.sin(2.0 * math.pi * t / 1.1)
    q = np.zeros((n, 9))
    qdot = np.zeros((n, 9))
    qdot[:, 0] = vx
    q[:, 0] = np.concatenate(([0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * np.diff(t))))
    q[:, 1] = 1.2
    steps = int(t_end / 0.55)
    metrics = dict(  # a subset of the simulator's `walktune.sim.metrics.Metrics` fields, with made-up values
        status=status, actuation=actuation, speed=speed, cot_positive=cot, cot_absolute=1.3 * cot,
        cot_elements=1.1 * cot, double_support=0.1 + 0.1 * (1.0 - min(max(m, 0.0), 1.0)), steps=steps,
        step_length=speed * 0.55, step_period=0.55, peak_torque=0.2 * k, impacts=steps, ground_pull=0.0, t_end=t_end,
        stride_spread=0.01 + 0.1 * (1.0 - m) if walking else float("nan"))
    return RolloutResult(status=status, reason=reason, t_end=t_end, actuation=actuation, t=t, q=q, qdot=qdot,
                         u=np.zeros((n, 6)), active=np.zeros(n, dtype=int), leg_states=np.ones((n, 2), dtype=int),
                         events=(), metrics=metrics)
