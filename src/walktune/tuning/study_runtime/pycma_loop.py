"""pycma's CMA-ES driven by ask/tell, every evaluation a trial of the Optuna study.

The evolution strategy (`cma.CMAEvolutionStrategy`) works in the unit box
[0, 1]^d of the search space (`SearchSpace.to_unit` / `from_unit`,
log-scaled where the study asks), with pycma's bound handling, starting from
the base gains (clipped into the box) with step sigma0 (default 0.25).
Each candidate becomes a trial: its parameters are enqueued
(`study.enqueue_trial`) and the trial is created with
`study.ask(fixed_distributions)`, scored like every other trial
(`walktune.tuning.study_runtime.trial.record_evaluation`) and finished with `study.tell`;
so pycma's trials sit in the same storage, with the same values,
constraints and user attrs as those of Optuna's samplers. pycma is told
the trial's (penalized) value, negated for a maximized objective.

The CMA state lives in the storage (no pickles): pycma draws its samples
from its own seeded generator (options 'seed' and 'randn'), so its state is
a deterministic function of the values it was told. Every worker rebuilds
the strategy and replays it: each candidate asked is matched, by the trial
user attr 'cma' = [restart, generation, index], with the COMPLETE trial
that scored it, and that trial's value is told instead of evaluating. A
replayed candidate that does not match its stored trial (the study or pycma
changed) is an error.

Several workers, one search: in the current generation a worker claims
(under `walktune.tuning.study_runtime.storage.storage_lock`) a candidate that has no
COMPLETE or RUNNING trial, evaluates it and tells the study; with nothing
left to claim it waits until the generation's trials are COMPLETE, then
tells pycma and moves on. The candidate of a trial that did not complete
(interrupted, failed, a worker killed) becomes claimable again. So K
workers, a worker joining late or a restarted one all continue the SAME
search, and no candidate is evaluated twice.
When pycma stops (its own termination criteria) it restarts from its best
point with the next seed.
"""
from __future__ import annotations

import logging
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from walktune import interrupt
from walktune.errors import ConfigError, WalktuneError
from walktune.tuning.evaluate import Rollout
from walktune.tuning.spec import StudySpec
from walktune.tuning.study_runtime.worker import MAX_CONSECUTIVE_FAILURES, POLL, fail_trial, fresh_trials, new_trial, run_trial

__all__ = ["run_pycma", "DEFAULT_SIGMA0", "MAX_RESTARTS"]

log = logging.getLogger(__name__)

#: Initial step of the strategy in the unit box.
DEFAULT_SIGMA0 = 0.25
#: Restarts after pycma's termination criteria before the loop gives up.
MAX_RESTARTS = 20


def _start_point(spec: StudySpec) -> np.ndarray:
    values = {}
    for p in spec.space.parameters:
        try:
            values[p.name] = spec.base_gains.get(p.name)
        except ConfigError:  # a tied name whose legs differ in the base (Gains.get says so): start mid-range
            values[p.name] = p.from_unit(0.5)
    return spec.space.to_unit(values)


def _new_strategy(x0: np.ndarray, spec: StudySpec, restart: int) -> Any:
    # imported here: it loads Pillow, pycma, matplotlib, scipy, which only this needs (start-up speed)
    import cma

    seed = int(np.random.SeedSequence([spec.seed, 7919, restart]).generate_state(1)[0]) | 1  # 0 means "time"
    opts = {
        "bounds": [0.0, 1.0],
        "seed": seed,
        "randn": np.random.RandomState(seed).randn,
        "verbose": -9,
    }
    if "popsize" in spec.sampler_options:
        opts["popsize"] = int(spec.sampler_options["popsize"])
    sigma0 = float(spec.sampler_options.get("sigma0", DEFAULT_SIGMA0))
    return cma.CMAEvolutionStrategy(list(map(float, x0)), sigma0, opts)


def _claim(worker: Any, spec: StudySpec, X: list[np.ndarray], key: tuple[int, int], target: int,
           sign: float) -> tuple[list[float | None], Any, int, bool]:
    """Under the lock: (f, a new trial for an unclaimed candidate or None, its index, study done)."""
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.trial import TrialState

    study, space = worker.study, spec.space
    worker.fail_stale()
    trials = fresh_trials(study, (TrialState.COMPLETE, TrialState.RUNNING))
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    if len(complete) >= target:
        return [], None, -1, True
    f: list[float | None] = [None] * len(X)
    taken = set()
    for t in trials:
        cma = t.user_attrs.get("cma")
        if cma is None or tuple(cma[:2]) != key:
            continue
        i = int(cma[2])
        if not 0 <= i < len(X):
            raise WalktuneError(f"study {spec.name!r}: trial {t.number} has cma index {i} outside the population")
        taken.add(i)
        if t.state == TrialState.COMPLETE and f[i] is None:
            if not np.allclose(space.to_unit(t.params), X[i], rtol=0, atol=1e-9):
                raise WalktuneError(
                    f"study {spec.name!r}: pycma replay does not match trial {t.number}"
                    " (the pycma version or the study changed); start a new study"
                )
            f[i] = sign * t.values[0]
    free = [i for i in range(len(X)) if i not in taken]
    if not free or len(trials) >= target:
        return f, None, -1, False
    i = free[0]
    wanted = [key[0], key[1], i]
    while True:
        study.enqueue_trial(space.from_unit(X[i]), user_attrs={"cma": wanted})
        trial = new_trial(worker, fixed_distributions=space.distributions())
        if trial.user_attrs.get("cma") == wanted:
            return f, trial, i, False
        fail_trial(worker, trial, "a stray queued trial (not this pycma candidate)")


def run_pycma(worker: Any, spec: StudySpec, target: int, *, deadline: float | None = None,
              rollout: Rollout | None = None, on_trial: Callable[[Any], None] | None = None) -> str:
    """Run the shared pycma search (module docstring) as one worker until
    the study has `target` COMPLETE trials, or `deadline` (time.monotonic)
    passes. Returns 'timeout', '' or why pycma stopped.
    Interrupted / KeyboardInterrupt: the running trial is told FAIL, then it propagates.
    """
    sign = 1.0 if spec.directions[0] == "minimize" else -1.0
    restart = 0
    es = _new_strategy(np.clip(_start_point(spec), 0.0, 1.0), spec, restart)
    failures = 0
    while True:
        if es.stop():
            if restart >= MAX_RESTARTS:
                return f"pycma stopped ({es.stop()}) after {MAX_RESTARTS} restarts"
            restart += 1
            log.info("pycma stopped (%s); restart %d from its best point", es.stop(), restart)
            es = _new_strategy(np.asarray(es.result.xbest, float), spec, restart)
            continue
        key = (restart, es.countiter)
        X = [np.asarray(x, float) for x in es.ask()]
        while True:
            interrupt.check()
            if deadline is not None and time.monotonic() > deadline:
                return "timeout"
            with worker.lock():
                f, trial, i, done = _claim(worker, spec, X, key, target, sign)
            if done:
                return ""
            if trial is not None:
                frozen = run_trial(worker, spec, trial, rollout)
                if frozen is None:
                    failures += 1
                    if failures >= MAX_CONSECUTIVE_FAILURES:
                        raise WalktuneError(f"study {spec.name!r}: {failures} pycma trials in a row failed")
                    continue
                failures = 0
                if on_trial is not None:
                    on_trial(frozen)
                continue
            if all(v is not None for v in f):
                break
            time.sleep(POLL)  # the rest of the generation runs elsewhere (or the budget ended)
        es.tell(X, f)
