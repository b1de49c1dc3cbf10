"""pycma's CMA-ES driven by ask/tell, every evaluation a trial of the Optuna study.

The evolution strategy (`cma.CMAEvolutionStrategy`) works in the unit box
[0, 1]^d of the search space (`SearchSpace.to_unit` / `from_unit`,
log-scaled where the study asks), with pycma's bound handling, starting from
the base gains (clipped into the box) with step sigma0 (default 0.25).
Each candidate becomes a trial: its parameters are enqueued
(`study.enqueue_trial`) and the trial is created with
`study.ask(fixed_distributions)`, scored like every other trial
(`walktune.tuning.study.record_evaluation`) and finished with `study.tell`;
so pycma's trials sit in the same storage, with the same values,
constraints and user attrs as those of Optuna's samplers. pycma is told
the trial's (penalized) value, negated for a maximized objective.

Resumption (no pickles): pycma draws its samples from its own seeded
generator (options 'seed' and 'randn'), so its state is a deterministic
function of the values it was told. On resume the loop rebuilds the
strategy and replays it: each candidate asked again is matched, by the
trial user attr 'cma' = [restart, generation, index], with the COMPLETE
trial that scored it before, and that trial's value is told again instead
of evaluating. The candidate of a trial that did not complete (interrupted,
failed) is evaluated anew as a new trial. A replayed candidate that does
not match its stored trial (the study or pycma changed) is an error.
When pycma stops (its own termination criteria) it restarts from its best
point with the next seed.
"""
from __future__ import annotations

import logging
import multiprocessing
import signal
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from walktune.errors import WalktuneError
from walktune.tuning.evaluate import Evaluation, Rollout
from walktune.tuning.spec import StudySpec

__all__ = ["run_pycma", "DEFAULT_SIGMA0", "MAX_RESTARTS"]

log = logging.getLogger(__name__)

#: Initial step of the strategy in the unit box.
DEFAULT_SIGMA0 = 0.25
#: Restarts after pycma's termination criteria before the loop gives up.
MAX_RESTARTS = 20


def _evaluate_job(job: tuple[StudySpec, dict, Rollout | None]) -> Evaluation:
    from walktune.tuning.study import evaluate_params

    spec, params, rollout = job
    return evaluate_params(spec, params, rollout)


def _ignore_sigint() -> None:  # pool processes: only the driver handles Ctrl-C
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _start_point(spec: StudySpec) -> np.ndarray:
    values = {}
    for p in spec.space.parameters:
        try:
            values[p.name] = spec.base_gains.get(p.name)
        except Exception:  # a tied name whose legs differ in the base: start mid-range
            values[p.name] = p.from_unit(0.5)
    return spec.space.to_unit(values)


def _new_strategy(x0: np.ndarray, spec: StudySpec, restart: int) -> Any:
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


def run_pycma(
    study: Any,
    spec: StudySpec,
    target: int,
    workers: int = 1,
    timeout: float | None = None,
    rollout: Rollout | None = None,
    on_trial: Callable[[Any], None] | None = None,
) -> str:
    """Run pycma on `study` until `target` trials are COMPLETE or `timeout` s
    pass (module docstring). workers > 1 evaluates a generation's candidates
    in that many processes. Returns a note ('' or why it stopped early).
    KeyboardInterrupt: running trials are told FAIL, then it propagates.
    """
    from optuna.trial import TrialState

    from walktune.tuning.study import record_evaluation

    space = spec.space
    dists = space.distributions()
    sign = 1.0 if spec.directions[0] == "minimize" else -1.0
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    n_complete = len(complete)
    done = {tuple(t.user_attrs["cma"]): t for t in complete if "cma" in t.user_attrs}
    restart = 0
    es = _new_strategy(np.clip(_start_point(spec), 0.0, 1.0), spec, restart)
    start = time.monotonic()
    pool = None
    if workers > 1:
        pool = multiprocessing.get_context("spawn").Pool(workers, initializer=_ignore_sigint)
    running: list[list[Any]] = []  # [candidate index, trial, Evaluation or AsyncResult]
    note = ""
    try:
        while n_complete < target:
            if es.stop():
                if restart >= MAX_RESTARTS:
                    return f"pycma stopped ({es.stop()}) after {MAX_RESTARTS} restarts"
                restart += 1
                log.info("pycma stopped (%s); restart %d from its best point", es.stop(), restart)
                es = _new_strategy(np.asarray(es.result.xbest, float), spec, restart)
                continue
            gen = es.countiter
            X = [np.asarray(x, float) for x in es.ask()]
            f: list[float | None] = [None] * len(X)
            todo = []
            for i, x in enumerate(X):
                old = done.get((restart, gen, i))
                if old is None:
                    todo.append(i)
                    continue
                if not np.allclose(space.to_unit(old.params), x, rtol=0, atol=1e-9):
                    raise WalktuneError(
                        f"study {spec.name!r}: pycma replay does not match trial {old.number}"
                        " (the pycma version or the study changed); start a new study"
                    )
                f[i] = sign * old.values[0]
            todo = todo[: target - n_complete]
            # A trial is created only when its candidate starts (at most `workers` running at a
            # time), so that Ctrl-C leaves no more than `workers` trials FAIL.
            window = max(1, workers)
            while todo or running:
                while todo and len(running) < window:
                    if timeout is not None and time.monotonic() - start > timeout:
                        todo.clear()
                        note = f"timeout after {timeout:g} s"
                        break
                    i = todo.pop(0)
                    study.enqueue_trial(space.from_unit(X[i]), user_attrs={"cma": [restart, gen, i]})
                    trial = study.ask(dists)
                    job = (spec, dict(trial.params), rollout)
                    entry: list[Any] = [i, trial, None]
                    running.append(entry)  # before evaluating: a Ctrl-C in there must find the trial
                    entry[2] = pool.apply_async(_evaluate_job, (job,)) if pool is not None else _evaluate_job(job)
                ready = next((r for r in running if pool is None or r[2].ready()), None)
                if ready is None:
                    time.sleep(0.02)
                    continue
                i, trial, outcome = ready
                evaluation = outcome if pool is None else outcome.get()
                values = record_evaluation(trial, spec, evaluation)
                frozen = study.tell(trial, values[0])
                running.remove(ready)
                n_complete += 1
                f[i] = sign * values[0]
                if on_trial is not None:
                    on_trial(frozen)
            if note:
                return note
            if any(v is None for v in f):
                break  # the budget ended inside this generation; a resumed run completes it
            es.tell(X, f)
        return ""
    except BaseException:
        for _, trial, _ in running:
            try:
                study.tell(trial, state=TrialState.FAIL)
            except Exception:  # already finished
                pass
        raise
    finally:
        if pool is not None:
            pool.terminate()
            pool.join()
