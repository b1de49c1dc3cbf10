"""Experiment 4 (Fig. 12): robustness to a wrong model in the controller.

In each of `trials` runs the M and A that eq. (15) uses are varied element
-wise, M_ij (1 + n1_ij), A_ij (1 + n2_ij), n ~ N(0, sigma^2) drawn once per
run (`walktune.ControllerModel.perturbed`), while the plant keeps the exact
ones. The paper: 100 runs, sigma = 0.1, 92 walked, the 8 falls all in the
starting steps.

Seeds: trial i draws with seed `trial_seed(seed, i, k)` (numpy
SeedSequence([seed, i, k])), k = 0 first.

Positive definiteness: n1 is symmetric, so the perturbed M is symmetric;
it is not positive definite for every q and every draw. Rule: a draw whose
perturbed M(q) * M_scale has an eigenvalue <= PD_FLOOR at any sample (every
10 ms) of the unperturbed run of the same gait and mode is rejected and
redrawn with k + 1. Each accepted run's own trajectory is checked again
afterwards (`pd_min`); the report gives both counts. (A run whose
controller meets a non-PD M anyway cannot factor it: eq. (15) yields NaN,
the run diverges and counts as a fall.)

In `ideal` mode eq. (15) does not drive the plant; there the simulator
drives it with Q_d + E (u_model - u_exact), the torque error that the wrong
model introduces, under the ideal mode's contact handling (when the
simulator supports it: `ideal_effective` says whether any run differed from
the exact one).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from walktune.experiments._format import status_text
from walktune.experiments.verdict import Verdict
from walktune.experiments.gaits import GAITS, GaitSpec
from walktune.batch.model_draws import MAX_REDRAWS, PD_FLOOR, draw_models, trial_seed
from walktune.batch.runner import ModelDraw, RolloutSummary, run_batch
from walktune.experiments.speeds import gait_task
from walktune.sim.status import Status
from walktune.plant.variant import Actuation

__all__ = [
    "PD_FLOOR",
    "START_WINDOW",
    "MAX_REDRAWS",
    "trial_seed",
    "Trial",
    "UncertaintyResult",
    "draw_models",
    "run_uncertainty",
    "PAPER",
    "WALK_TARGET",
    "paper_claim",
    "verdict",
    "definition",
    "findings",
]

#: The paper's claim (Fig. 12): of 100 runs with sigma = 0.1, 92 walked and the
#: 8 falls all came in the starting steps.
PAPER = {"trials": 100, "sigma": 0.1, "walked": 92, "falls": 8}
#: The target: at least this fraction of the runs walk.
WALK_TARGET = 0.9

#: A fall before this time (s) is a fall "in the starting steps" (about the first five steps).
START_WINDOW = 3.0


def _fell(summary: RolloutSummary) -> bool:
    """A fall, divergence, chattering or budget: not a walk, a stall or an error."""
    return summary.fell and summary.status != Status.ERROR


@dataclass(frozen=True)
class Trial:
    """One run: index, the draw used, how many draws were rejected before it
    (non-PD along the nominal run), the smallest eigenvalue of the
    controller's M along the nominal run, and the rollout's summary (coarse
    trajectory; `summary.pd_min` is that eigenvalue along its own run)."""

    index: int
    draw: ModelDraw
    rejected: int
    pd_min_nominal: float
    summary: RolloutSummary


@dataclass(frozen=True)
class UncertaintyResult:
    """The trials of one mode.

    mode; gait: the spec; sigma; seed; duration (s); nominal: the exact
    model's run; trials."""

    mode: str
    gait: GaitSpec
    sigma: float
    seed: int
    duration: float
    nominal: RolloutSummary
    trials: tuple[Trial, ...]

    @property
    def walked(self) -> int:
        """Runs that walked to the end (status 'walking')."""
        return sum(t.summary.walked for t in self.trials)

    @property
    def stalled(self) -> int:
        """Runs that stopped walking without falling (status 'stalled')."""
        return sum(t.summary.status == Status.STALLED for t in self.trials)

    @property
    def falls(self) -> int:
        """Runs that fell (or diverged, chattered, ran out of budget); a run that raised is an error
        (`errors`), never a fall."""
        return sum(_fell(t.summary) for t in self.trials)

    def fall_times(self) -> list[float]:
        return [t.summary.t_end for t in self.trials if _fell(t.summary)]

    @property
    def early_falls(self) -> int:
        """Falls before START_WINDOW s."""
        return sum(x < START_WINDOW for x in self.fall_times())

    @property
    def errors(self) -> int:
        """Runs that raised (status 'error'): not physics, neither walks nor falls."""
        return sum(t.summary.status == Status.ERROR for t in self.trials)

    @property
    def redraws(self) -> int:
        return sum(t.rejected for t in self.trials)

    @property
    def non_pd_runs(self) -> int:
        """Accepted runs whose controller M had an eigenvalue <= PD_FLOOR somewhere on their own run."""
        return sum(math.isfinite(t.summary.pd_min) and t.summary.pd_min <= PD_FLOOR for t in self.trials)

    def ideal_effective(self, tol: float = 1e-9) -> bool:
        """True when some trial's trajectory differs from the nominal one (in
        `ideal`, that the simulator applies the model error at all)."""
        ref = self.nominal
        for t in self.trials:
            s = t.summary
            n = min(s.t.size, ref.t.size)
            if s.t.size != ref.t.size or (n and np.abs(s.qdot[:n, 0] - ref.qdot[:n, 0]).max() > tol):
                return True
        return False


def run_uncertainty(trials: int = 100, sigma: float = 0.1, seed: int = 0,
                    modes: Sequence[Actuation] = (Actuation.JOINTS, Actuation.IDEAL),
                    gait: str | GaitSpec = "normal", duration: float = 10.0, workers: int = 1,
                    progress: bool = False) -> dict[Actuation, UncertaintyResult]:
    """Experiment 4 in each mode: {mode: UncertaintyResult}. The gait
    (default: Table II from fig4, the paper's normal walk) is run once with
    the exact model (the nominal run), then `trials` times with draws."""
    if trials < 1:
        raise ValueError(f"trials = {trials!r}: expected >= 1")
    if not sigma >= 0:
        raise ValueError(f"sigma = {sigma!r}: expected >= 0")
    spec = GAITS[gait] if isinstance(gait, str) else gait
    nominal = run_batch([gait_task(spec, m, duration, keep="coarse") for m in modes], workers=workers,
                        desc="uncertainty: nominal")
    results = {}
    for mode, nom in zip(modes, nominal):
        q = nom.q if nom.q.size else np.atleast_2d(gait_task(spec, mode, duration).q0)
        draws = draw_models(q, trials, sigma, seed)
        base = gait_task(spec, mode, duration, keep="coarse")
        tasks = [replace(base, label=f"uncertainty {i} ({mode})", model=d, pd_check=True)
                 for i, (d, _, _) in enumerate(draws)]
        summaries = run_batch(tasks, workers=workers, progress=progress, desc=f"uncertainty ({mode})")
        results[mode] = UncertaintyResult(
            mode=mode, gait=spec, sigma=float(sigma), seed=int(seed), duration=float(duration), nominal=nom,
            trials=tuple(Trial(i, d, k, low, s) for i, ((d, k, low), s) in enumerate(zip(draws, summaries))),
        )
    return results


def paper_claim() -> str:
    """'92 of 100 walked; 8 falls, all in the starting steps'."""
    return f"{PAPER['walked']} of {PAPER['trials']} walked; {PAPER['falls']} falls, all in the starting steps"


def verdict(result: UncertaintyResult) -> Verdict:
    """Experiment 4 in one mode: at least WALK_TARGET of the runs walk; not
    judged (passed None) when the exact model's own run does not walk."""
    if not result.nominal.walked:
        return Verdict(None, "not meaningful: the gait does not walk with the exact model")
    if result.errors:  # an exception is not a fall: the count it spoils is not judged
        return Verdict(None, f"not judged: {result.errors} of {len(result.trials)} runs raised (errors, not falls)")
    n, total = result.walked, len(result.trials)
    if n >= WALK_TARGET * total:
        return Verdict(True, f"matches (>= {100 * WALK_TARGET:.0f} %)")
    return Verdict(False, f"differs: {n} of {total}")


def definition(sigma: float, seed: int) -> str:
    """How the runs are drawn and counted (the report's definitions)."""
    return ("Model uncertainty: gait = Table II from fig4 (the paper's normal walk; the paper does not name it); "
            f"sigma = {sigma:g}; trial i's draw uses SeedSequence([{seed}, i, k]), k = 0 unless redrawn (PD rule "
            "below). Walked = walking at the end of the run; stalled (stopped walking without a fall) is counted "
            "apart; a fall = any other status but an error (a run that raised: counted apart, and the verdict is"
            " then not judged).")


def findings(results: dict[str, UncertaintyResult]) -> list[str]:
    """Notes for the report: modes whose exact-model run does not walk."""
    return [f"uncertainty, {mode}: the exact model's run {status_text(res.nominal)}; the count of "
            "walking runs says little until the exact gait walks."
            for mode, res in results.items() if not res.nominal.walked]
