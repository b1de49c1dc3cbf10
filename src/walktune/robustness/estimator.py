"""The per-step fall rate and the mean first-passage time of censored episodes.

The model (Byl & Tedrake 2009, "Metastable walking machines"): every step
is a Bernoulli trial in which the walker falls with the same chance p,
independently of the other steps. An episode walks until it falls or until
it has taken K steps; one that reaches K is right-censored (it did not fall,
and would have walked on). Episode i completed n_i steps; fell_i says
whether it fell (in its step n_i + 1). Then:

- the trials: N = sum_i (n_i + fell_i), every step attempted (the step in
  which an episode fell counts: it was attempted and failed); the falls
  F = sum_i fell_i;
- the likelihood of the censored episodes is p^F (1 - p)^(N - F), whatever
  K is (censoring only ends the product early), so the maximum-likelihood
  rate is p_hat = F / N (the geometric MLE; for small p the exponential /
  Poisson MLE falls / exposure is the same number);
- the 95 % interval of p is Clopper-Pearson's exact binomial interval on F
  falls in N trials: [B(0.025; F, N - F + 1), B(0.975; F + 1, N - F)], B the
  Beta quantile (0 below when F = 0, 1 above when F = N). Exact means that
  it covers p in at least 95 % of repetitions for a fixed N; here N is
  itself random (an episode stops at its fall), which the test of
  tests/test_robustness_estimator.py measures on the Bernoulli walker
  (`walktune.testing.bernoulli`): the coverage stays at or above 95 %;
- the MFPT, the expected number of steps up to and including the fall, is
  1 / p (geometric on 1, 2, ...); mfpt = N / F, its two-sided 95 %
  interval [1 / p_hi, 1 / p_lo], and its one-sided 95 % lower bound
  mfpt_lower95 = 1 / B(0.95; F + 1, N - F) (the one-sided upper bound of p).
  When nothing fell, mfpt is unbounded (None in JSON) and the lower bound is
  1 / (1 - 0.05^(1/N)), about N / 3 (the rule of three).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

__all__ = ["CONFIDENCE", "FallRate", "estimate_fall_rate", "clopper_pearson", "upper_bound"]

#: The confidence of every interval and bound of this module.
CONFIDENCE = 0.95


def clopper_pearson(falls: int, trials: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """The exact two-sided interval (lo, hi) of a Bernoulli chance from
    `falls` successes in `trials` trials (module docstring)."""
    # deferred: scipy.stats takes ~1 s to import; only the interval needs it
    from scipy.stats import beta

    _check(falls, trials)
    a = 1.0 - confidence
    lo = 0.0 if falls == 0 else float(beta.ppf(a / 2, falls, trials - falls + 1))
    hi = 1.0 if falls == trials else float(beta.ppf(1 - a / 2, falls + 1, trials - falls))
    return lo, hi


def upper_bound(falls: int, trials: int, confidence: float = CONFIDENCE) -> float:
    """The exact one-sided upper bound of a Bernoulli chance (Clopper-Pearson):
    the chance p with P(at most `falls` in `trials` | p) = 1 - confidence."""
    # deferred: scipy.stats takes ~1 s to import; only the interval needs it
    from scipy.stats import beta

    _check(falls, trials)
    if falls == trials:
        return 1.0
    return float(beta.ppf(confidence, falls + 1, trials - falls))


def _check(falls: int, trials: int) -> None:
    if not (isinstance(falls, int) and isinstance(trials, int)) or not 0 <= falls <= trials:
        raise ValueError(f"falls = {falls!r}, trials = {trials!r}: expected whole numbers 0 <= falls <= trials")


def _inverse(p: float) -> float:
    return math.inf if p <= 0.0 else 1.0 / p


@dataclass(frozen=True)
class FallRate:
    """The estimate of a set of censored episodes (module docstring).

    episodes: how many; falls: how many fell (F); steps: completed steps
    summed over the episodes; trials: steps attempted (N = steps + falls);
    fall_rate: F / N, falls per step; fall_rate_ci95: its exact two-sided
    95 % interval (Clopper-Pearson), falls per step; mfpt: N / F, steps
    (inf when nothing fell); mfpt_ci95: (1 / hi, 1 / lo) steps (inf above
    when nothing fell); mfpt_lower95: the one-sided 95 % lower bound, steps
    (about steps / 3 when nothing fell, the rule of three). Empty (no
    episode): zero trials, rate NaN, bounds 0 and inf.
    """

    episodes: int
    falls: int
    steps: int
    trials: int
    fall_rate: float
    fall_rate_ci95: tuple[float, float]
    mfpt: float
    mfpt_ci95: tuple[float, float]
    mfpt_lower95: float

    #: how the interval is computed, for reports
    method = "Clopper-Pearson exact binomial interval on the falls, every attempted step a Bernoulli trial"

    def as_dict(self) -> dict[str, object]:
        """Plain data (inf and NaN as None, as JSON has them)."""
        def num(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {"episodes": self.episodes, "falls": self.falls, "steps_total": self.steps, "trials": self.trials,
                "fall_rate": num(self.fall_rate), "fall_rate_ci95": [num(x) for x in self.fall_rate_ci95],
                "mfpt": num(self.mfpt), "mfpt_ci95": [num(x) for x in self.mfpt_ci95],
                "mfpt_lower95": num(self.mfpt_lower95), "interval": self.method}


def estimate_fall_rate(steps: Sequence[int], fell: Sequence[bool]) -> FallRate:
    """The fall rate and MFPT of episodes that completed `steps[i]` steps
    and fell (`fell[i]` True) or were censored (False) (module docstring)."""
    if len(steps) != len(fell):
        raise ValueError(f"{len(steps)} step counts but {len(fell)} fall flags: expected one of each per episode")
    n = [int(s) for s in steps]
    if any(s < 0 for s in n):
        raise ValueError(f"steps: expected whole numbers >= 0, got {min(n)}")
    falls = sum(bool(f) for f in fell)
    total = sum(n)
    trials = total + falls
    if trials == 0:
        return FallRate(len(n), 0, 0, 0, math.nan, (0.0, 1.0), math.nan, (0.0, math.inf), 0.0)
    lo, hi = clopper_pearson(falls, trials)
    rate = falls / trials
    return FallRate(episodes=len(n), falls=falls, steps=total, trials=trials, fall_rate=rate,
                    fall_rate_ci95=(lo, hi), mfpt=_inverse(rate), mfpt_ci95=(_inverse(hi), _inverse(lo)),
                    mfpt_lower95=_inverse(upper_bound(falls, trials)))
