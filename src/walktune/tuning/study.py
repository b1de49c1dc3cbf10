"""Running a study: the Optuna study of a StudySpec, its trials, workers and resumption.

`run_study` runs or resumes a study. What one trial records (values with
the constraint penalty, constraints, user attrs) is `walktune.tuning.study_runtime.trial`;
how a worker joins a study, claims trials under the storage lock so that
n_trials is the study's total, seeds its sampler, fails the trials of dead
workers and stops on SIGINT / SIGTERM is `walktune.tuning.study_runtime.worker`.

Workers: ``workers=K > 1`` starts K processes (`walktune.tuning.study_runtime.workers`)
that each join the study and run the same loop; pycma runs its shared
ask/tell loop (`walktune.tuning.study_runtime.pycma_loop`) in each of them.
"""
from __future__ import annotations

import logging
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from walktune.codegen.cache import private_dir
from walktune.errors import ConfigError
from walktune.processes import workers_problem
from walktune.progress import progress_bar
from walktune.tuning.evaluate import Rollout
from walktune.tuning.spec import StudySpec
from walktune.tuning.study_runtime.lease import release
from walktune.tuning.study_runtime.storage import redact, storage_label, storage_lock
from walktune.tuning.study_runtime.trial import (
    PENALTY_WEIGHT,
    TrialObjective,
    evaluate_params,
    penalized_values,
    record_evaluation,
)
from walktune.tuning.study_runtime.worker import join_study, n_complete, open_study, quiet_optuna
from walktune.tuning.study_runtime.workers import run_here, run_workers
from walktune.version import version as walktune_version

__all__ = [
    "PENALTY_WEIGHT",
    "RunResult",
    "TrialObjective",
    "evaluate_params",
    "open_study",
    "penalized_values",
    "record_evaluation",
    "run_study",
    "walktune_version",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunResult:
    """What a run did: study name, storage (as shown), COMPLETE trials
    before and after, whether a signal ended it, wall time (s), a note
    (e.g. why pycma stopped early) or '', and one line per worker process
    that died (which, how, its last message)."""

    study_name: str
    storage: str
    n_before: int
    n_complete: int
    interrupted: bool
    elapsed: float
    note: str = ""
    failures: tuple[str, ...] = ()


class _Progress:
    """tqdm bar over COMPLETE trials with the best feasible value in the postfix."""

    def __init__(self, spec: StudySpec, total: int, initial: int, enabled: bool) -> None:
        self.spec = spec
        self.bar = progress_bar(total=total, initial=initial, desc=spec.name, unit="trial", enabled=enabled, leave=True)
        self.best: tuple[float, int] | None = None

    def consider(self, trial: Any) -> None:
        if self.spec.multi_objective or trial.values is None:
            return
        if any(c > 0 for c in trial.constraints.values()):
            return
        v = trial.values[0]
        better = self.best is None or (v < self.best[0] if self.spec.directions[0] == "minimize" else v > self.best[0])
        if better:
            self.best = (v, trial.number)
            self.bar.set_postfix_str(f"best {self.spec.objectives[0].metric}={v:.4g} (#{trial.number})", refresh=False)

    def advance_to(self, n: int) -> None:
        if n > self.bar.n:
            self.bar.update(n - self.bar.n)

    def close(self) -> None:
        self.bar.close()


def run_study(
    spec: StudySpec,
    *,
    n_trials: int | None = None,
    workers: int = 1,
    storage: str | None = None,
    timeout: float | None = None,
    progress: bool = True,
    rollout: Rollout | None = None,
    on_trial: Callable[[Any], None] | None = None,
) -> RunResult:
    """Run or resume the study of `spec` until `n_trials` (default: the
    spec's) trials are COMPLETE, or `timeout` s pass, or Ctrl-C.

    workers: processes (1: in this process); storage: overrides the
    spec's; progress: show a tqdm bar; rollout: the injected rollout (None:
    the real simulator; it must pickle, as worker processes get it); on_trial: called
    with each finished FrozenTrial (in-process runs only; tests use it to
    interrupt). A worker process that dies is named in RunResult.failures.
    """
    if workers_problem(workers) is not None:  # checked before any process starts
        raise ConfigError(f"--workers = {workers}: {workers_problem(workers)}")
    target = spec.n_trials if n_trials is None else int(n_trials)
    if target < 1:
        raise ConfigError(f"--n-trials = {target}: must be >= 1")
    if rollout is None:  # the real simulator: a kernel cache it may not use is refused before any trial
        private_dir()
    with quiet_optuna():
        return _run(spec, target, workers, storage, timeout, progress, rollout, on_trial)


def _run(spec: StudySpec, target: int, workers: int, storage: str | None, timeout: float | None, progress: bool,
         rollout: Rollout | None, on_trial: Callable[[Any], None] | None) -> RunResult:
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.trial import TrialState

    start = time.monotonic()
    deadline = None if timeout is None else start + timeout
    if workers == 1:
        worker = join_study(spec, storage=storage, rollout=rollout)
        study = worker.study
    else:
        with storage_lock(storage if storage is not None else spec.storage):
            study, _ = open_study(spec, storage=storage, rollout=rollout)
    label = storage_label(storage if storage is not None else spec.storage)
    n_before = n_complete(study)
    if n_before >= target:
        if workers == 1:
            release(worker.lease)
        return RunResult(spec.name, redact(label), n_before, n_before, False, 0.0, f"already {n_before} complete trials")
    bar = _Progress(spec, target, n_before, progress)
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        bar.consider(t)
    interrupted, note = False, ""
    failures: Sequence[str] = ()

    def finished(trial: Any) -> None:
        if trial.state == TrialState.COMPLETE:
            bar.consider(trial)
            bar.advance_to(n_complete(study))
        if on_trial is not None:
            on_trial(trial)

    try:
        if workers == 1:
            try:
                note = run_here(worker, spec, target, deadline, rollout, finished)
            finally:
                release(worker.lease)
        else:
            failures = run_workers(study, spec, storage, target, workers, timeout, rollout, bar)
    except KeyboardInterrupt:
        interrupted = True
        log.info("interrupted: finished trials are kept")
    finally:
        bar.close()
    n_after = n_complete(study)
    if note == "timeout":
        note = f"timeout after {timeout:g} s"
    return RunResult(spec.name, redact(label), n_before, n_after, interrupted, time.monotonic() - start, note,
                     tuple(failures))
