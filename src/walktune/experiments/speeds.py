"""Experiment 1 (Figs. 4-9): Table II at three stance hip stiffnesses.

k_d2 (state 1) = 600 from fig6, 700 from fig4, 800 from fig5, 10 s each;
the paper: 0.68, 0.81, 0.92 m/s; c_mt 0.17, 0.19, 0.22; double support
18.3, 15.6, 16 %. Also the runner of any list of gaits (`run_gaits`), used
by the Table III experiment.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

from walktune.experiments._format import signed_percent, status_text
from walktune.experiments.verdict import Verdict
from walktune.experiments.gaits import GaitSpec, SPEED_GAITS, load_gains, relative_error
from walktune.batch.runner import RolloutSummary, RolloutTask, find_run, run_batch, start_task
from walktune.plant.variant import Actuation
from walktune.experiments.names import MODES

__all__ = ["GaitRun", "GaitsResult", "run_gaits", "run_speeds", "SPEED_TOLERANCE", "COST_TOLERANCE", "COST_METRIC",
           "METRIC_KEYS", "PAPER",
           "paper_gait", "paper_order", "gait_verdict", "order_verdict", "verdict", "DEFINITION"]

#: The target: speeds within 10 % of the paper's.
SPEED_TOLERANCE = 0.10
#: The paper's c_mt is our cot_positive: the positive mechanical work of the
#: six joint actuators (the eq. (15) torques) / (M g distance). The paper
#: defines c_mt as mechanical energy / (weight x distance) and compares it with
#: Asimo's 1.6 and the Cornell walker's 0.05 from Collins et al. (2005), its
#: ref. [14], which count the actuators' positive work. (cot_elements, the
#: spring-dampers' positive work, happens to lie closer to the paper's numbers
#: but is not the actuators' energy.)
COST_METRIC = "cot_positive"
#: ... and a cost matches within the speeds' 10 % of the paper's c_mt.
COST_TOLERANCE = 0.10
#: The paper's claim (Figs. 4-7): the three Table II gaits walk at these
#: speeds (m/s), which rise with k_d2 in state 1 in this order.
PAPER = {
    "order": tuple(g.key for g in SPEED_GAITS),
    "speed": {g.key: g.paper["speed"] for g in SPEED_GAITS},
}
#: How a gait is judged (the report's definitions).
DEFINITION = (
    "Speeds: mean forward speed of the torso CoM over [5, 10] s (Fig. 7's T1, T2); a gait counts when it walks "
    f"the whole run; 'matches' = within {100 * SPEED_TOLERANCE:.0f} % of the paper. Costs: c_mt = {COST_METRIC} "
    f"(the actuators' positive work, as the paper's ref. [14] counts it) over the same window; it matches within "
    f"{100 * COST_TOLERANCE:.0f} % of the paper's c_mt. A gait matches when its speed and (where the paper gives "
    "one) its c_mt both match."
)
#: Metrics reported for every gait.
METRIC_KEYS = ("speed", "cot_positive", "cot_absolute", "cot_elements", "double_support", "ground_pull",
               "step_length", "step_period", "peak_torque", "stride_spread", "inconsistent_time")


@dataclass(frozen=True)
class GaitRun:
    """One gait in one actuation mode: its spec, mode ('ideal' | 'joints')
    and the rollout's summary (full trajectory)."""

    spec: GaitSpec
    mode: str
    summary: RolloutSummary

    @property
    def speed(self) -> float:
        """Mean forward speed of the torso CoM over [5, 10] s, m/s (NaN when it fell)."""
        return self.summary.walked_speed

    def speed_error(self) -> float:
        """(ours - paper) / paper of the speed; NaN when not walking or no paper value."""
        return relative_error(self.speed, self.spec.paper.get("speed"))

    def cost_error(self) -> float:
        """(ours - paper) / paper of c_mt (COST_METRIC); NaN when not walking or no paper value."""
        return relative_error(self.summary.metric(COST_METRIC), self.spec.paper.get("cot"))

    def within_tolerance(self) -> bool:
        """Walked the whole run with a speed within SPEED_TOLERANCE of the
        paper's and, where the paper gives a c_mt, a cost within COST_TOLERANCE."""
        err = self.speed_error()
        if not (self.summary.walked and math.isfinite(err) and abs(err) <= SPEED_TOLERANCE):
            return False
        if "cot" not in self.spec.paper:
            return True
        cost = self.cost_error()
        return math.isfinite(cost) and abs(cost) <= COST_TOLERANCE


@dataclass(frozen=True)
class GaitsResult:
    """Runs of a list of gaits in the given modes.

    name: the experiment ('speeds', 'table3'); duration: s; modes; runs:
    one GaitRun per (gait, mode), gaits in spec order."""

    name: str
    duration: float
    modes: tuple[str, ...]
    runs: tuple[GaitRun, ...]

    def get(self, key: str, mode: str) -> GaitRun:
        return find_run(self.runs, key, mode, key_of=lambda r: r.spec.key, what=self.name)

    def keys(self) -> list[str]:
        out: list[str] = []
        for run in self.runs:
            if run.spec.key not in out:
                out.append(run.spec.key)
        return out

    def in_order(self, mode: str) -> bool:
        """The speeds increase along the gaits' order (slow < normal < fast), all walking."""
        speeds = [self.get(k, mode).speed for k in self.keys()]
        return all(math.isfinite(v) for v in speeds) and all(a < b for a, b in zip(speeds, speeds[1:]))

    def passed(self, mode: str) -> bool:
        """Every gait walks with a speed within tolerance, and in the paper's order."""
        runs = [self.get(k, mode) for k in self.keys()]
        return all(r.within_tolerance() for r in runs) and (len(runs) < 2 or self.in_order(mode))


def gait_task(spec: GaitSpec, mode: str, duration: float, keep: str = "full") -> RolloutTask:
    """The rollout of a gait: its gains, its initial state (at rest unless
    the spec's initial_state gives qdot) settled on level ground by the
    contact points the state names, on its robot with its friction."""
    label = f"{spec.key} ({mode})"
    if spec.initial_state is None:
        return replace(start_task(label, load_gains(spec), spec.initial, mode, duration, keep=keep), robot=spec.robot,
                       friction=spec.friction)
    st = spec.initial_state
    return RolloutTask(label, load_gains(spec), tuple(st.q), duration, mode, touching=tuple(st.contact) or None,
                       qdot0=tuple(st.qdot), keep=keep, robot=spec.robot, friction=spec.friction)


def run_gaits(name: str, specs: Sequence[GaitSpec], modes: Sequence[Actuation] = MODES,
              duration: float = 10.0, workers: int = 1, progress: bool = False) -> GaitsResult:
    """Roll out each gait in each mode for `duration` s (pure: the same
    inputs give the same result)."""
    pairs = [(spec, mode) for mode in modes for spec in specs]
    summaries = run_batch([gait_task(s, m, duration) for s, m in pairs], workers=workers, progress=progress,
                          desc=name)
    runs = tuple(GaitRun(s, m, r) for (s, m), r in zip(pairs, summaries))
    order = {s.key: i for i, s in enumerate(specs)}
    runs = tuple(sorted(runs, key=lambda r: (order[r.spec.key], tuple(modes).index(r.mode))))
    return GaitsResult(name, float(duration), tuple(modes), runs)


def run_speeds(modes: Sequence[Actuation] = MODES, duration: float = 10.0, workers: int = 1,
               progress: bool = False) -> GaitsResult:
    """Experiment 1: the three Table II gaits (slow, normal, fast) in each mode."""
    return run_gaits("speeds", SPEED_GAITS, modes, duration, workers, progress)


def paper_gait(spec: GaitSpec) -> str:
    """The paper's numbers of a gait: '0.81 m/s, c_mt 0.19, DS 15.6 %'."""
    p = spec.paper
    parts = [f"{p['speed']:.2f} m/s"] if "speed" in p else []
    if "cot" in p:
        parts.append(f"c_mt {p['cot']:.2f}")
    if "double_support" in p:
        parts.append(f"DS {100 * p['double_support']:.1f} %")
    return ", ".join(parts)


def paper_order() -> str:
    """The paper's speeds in order: '0.68 < 0.81 < 0.92'."""
    return " < ".join(f"{PAPER['speed'][k]:.2f}" for k in PAPER["order"])


def _judged(err: float, tol: float) -> str:
    return f"matches ({signed_percent(err)})" if abs(err) <= tol else f"differs by {signed_percent(err)}"


def gait_verdict(run: GaitRun) -> Verdict:
    """The speed against the paper's ('matches (+3 %)' within SPEED_TOLERANCE,
    'differs by +15 %') and, where the paper gives a c_mt, the cost too
    ('speed matches (-2 %), c_mt differs by -25 %'); 'walks' (no paper
    speed) or 'fails (fell at ...)'. Passed: both match."""
    s = run.summary
    if not s.walked:
        return Verdict(False, f"fails ({status_text(s)})")
    err = run.speed_error()
    if not math.isfinite(err):
        return Verdict(None, "walks")
    if "cot" not in run.spec.paper:
        return Verdict(abs(err) <= SPEED_TOLERANCE, _judged(err, SPEED_TOLERANCE))
    cost = run.cost_error()
    cost_text = _judged(cost, COST_TOLERANCE) if math.isfinite(cost) else "not measured"
    return Verdict(run.within_tolerance(), f"speed {_judged(err, SPEED_TOLERANCE)}, c_mt {cost_text}")


def order_verdict(result: GaitsResult, mode: str) -> Verdict:
    """'in order' when the speeds rise in the paper's order, all walking."""
    ok = result.in_order(mode)
    return Verdict(ok, "in order" if ok else "not in order")


def verdict(result: GaitsResult, mode: str) -> Verdict:
    """Experiment 1 in one mode: every gait matches its speed and the order holds."""
    gaits = [gait_verdict(result.get(k, mode)) for k in result.keys()]
    order = order_verdict(result, mode)
    text = "; ".join([f"{k}: {v.text}" for k, v in zip(result.keys(), gaits)] + [order.text])
    return Verdict(result.passed(mode), text)
