"""Worker processes of one run: start, supervise, stop.

`run_workers` starts K spawn processes. Each joins the study
(`walktune.tuning.study.join_study`: its own storage handle, slot, seed)
and runs the shared loop (`optimize`, or pycma's) to the study's total;
the parent only feeds the progress bar from the storage and supervises:

- a SIGINT/SIGTERM to the parent alone (`walktune.interrupt`) is passed to
  the workers as SIGTERM; each one tells its trial FAIL and exits. A worker
  still alive after `STOP_WAIT` s is killed, and its RUNNING trial is
  failed through its lease, so no RUNNING trial is left behind;
- a worker asks the kernel for SIGTERM when the parent dies
  (PR_SET_PDEATHSIG), so a parent killed with SIGKILL stops its workers too;
- a worker that dies otherwise is reported: which one, how (exit status or
  signal) and its last message (each worker appends one-line messages to
  its own file in a temporary folder). The other workers finish the study
  and fail the dead one's trial through its lease.
"""
from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from walktune import interrupt
from walktune.errors import WalktuneError, WriteError
from walktune.tuning.study_runtime.lease import fail_stale
from walktune.tuning.study_runtime.pycma_loop import run_pycma
from walktune.tuning.study_runtime.storage import storage_lock
from walktune.tuning.study_runtime.worker import Worker, join_study, optimize, quiet_optuna

__all__ = ["STOP_WAIT", "run_here", "run_workers"]

#: Seconds the workers get to stop after a signal before they are killed.
STOP_WAIT = 4.0
_PR_SET_PDEATHSIG = 1


def run_here(worker: Worker, spec: Any, target: int, deadline: float | None, rollout: Any,
             on_trial: Any) -> str:
    """Run the study's loop in this process (pycma's shared search, or Optuna's samplers)."""
    if spec.sampler == "pycma":
        return run_pycma(worker, spec, target, deadline=deadline, rollout=rollout, on_trial=on_trial)
    return optimize(worker, spec, target, deadline, rollout, on_trial)


def _die_with_parent() -> None:
    with contextlib.suppress(Exception):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _worker_main(spec: Any, storage: str | None, target: int, timeout: float | None, rollout: Any,
                 message_file: str, parent: int) -> None:
    """One worker process: join the study and run the loop; exit 128+signal when interrupted."""
    interrupt.install()
    _die_with_parent()
    if os.getppid() != parent:  # the parent died before the request took effect
        sys.exit(143)

    def note(message: str) -> None:
        with contextlib.suppress(OSError), open(message_file, "a") as f:  # a full disk loses a message, not the run
            f.write(" ".join(message.split()) + "\n")

    deadline = None if timeout is None else time.monotonic() + timeout
    try:
        _work(spec, storage, target, deadline, rollout, note)
    finally:
        interrupt.disarm()


def _work(spec: Any, storage: str | None, target: int, deadline: float | None, rollout: Any, note: Any) -> None:
    try:
        with quiet_optuna():
            worker = join_study(spec, storage=storage, note=note, rollout=rollout)
            note(f"joined as slot {worker.slot}")
            run_here(worker, spec, target, deadline, rollout, None)
    except interrupt.Interrupted as exc:
        note(f"stopped by {signal.Signals(exc.signum).name}")
        sys.exit(exc.exit_status)
    except KeyboardInterrupt:
        note("stopped by KeyboardInterrupt")
        sys.exit(130)
    except WriteError as exc:  # a full disk: the parent reports it as the run's one error line
        note(f"{_NO_ROOM}{exc}")
        sys.exit(1)
    except WalktuneError as exc:
        note(f"error: {exc}")
        sys.exit(1)
    except BaseException as exc:
        note(f"crashed: {type(exc).__name__}: {exc}")
        raise


#: The message prefix of a worker that stopped on a write that found no room (a full disk).
_NO_ROOM = "no room: "


def _last_message(path: Path) -> str:
    try:
        lines = path.read_text().splitlines()
    except OSError:
        return "(no message)"
    return lines[-1] if lines else "(no message)"


def _how(code: int | None) -> str:
    if code is None:
        return "still running"
    if code < 0:
        return f"killed by {signal.Signals(-code).name}"
    return f"exit status {code}"


def run_workers(study: Any, spec: Any, storage: str | None, target: int, workers: int, timeout: float | None,
                rollout: Any, bar: Any) -> list[str]:
    """Run K worker processes to the study's total (module docstring).

    Returns one line per worker that died unasked; raises Interrupted on a
    signal, after the workers stopped.
    """
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.trial import TrialState

    ctx = multiprocessing.get_context("spawn")
    folder = Path(tempfile.mkdtemp(prefix="walktune-workers-"))
    files = [folder / f"worker-{k}.txt" for k in range(workers)]
    procs = [
        ctx.Process(target=_worker_main, name=f"walktune-worker-{k}",
                    args=(spec, storage, target, timeout, rollout, str(files[k]), os.getpid()))
        for k in range(workers)
    ]
    for p in procs:
        p.start()
    seen: set[int] = set()

    def poll() -> None:
        done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
        for t in done:
            if t.number not in seen:
                seen.add(t.number)
                bar.consider(t)
        bar.advance_to(len(done))

    try:
        tick = 0
        while any(p.is_alive() for p in procs):
            interrupt.check()
            time.sleep(0.2)
            tick += 1
            if tick % 5 == 0:  # the storage once a second
                poll()
    except KeyboardInterrupt:
        for p in procs:
            if p.is_alive() and p.pid is not None:
                os.kill(p.pid, signal.SIGTERM)
        end = time.monotonic() + STOP_WAIT
        for p in procs:
            p.join(timeout=max(0.0, end - time.monotonic()))
        killed = [p for p in procs if p.is_alive()]
        for p in killed:
            p.kill()
            p.join()
        if killed:  # their trials are RUNNING with dead leases
            with storage_lock(storage if storage is not None else spec.storage):
                fail_stale(study, retry=spec.sampler != "pycma", heartbeat=False)
        poll()
        raise
    finally:
        for p in procs:
            p.join(timeout=0)
    poll()
    failures, no_room = [], []
    for p, path in zip(procs, files):
        if p.exitcode != 0 and _last_message(path).startswith(_NO_ROOM):
            no_room.append(_last_message(path)[len(_NO_ROOM):])
        if p.exitcode != 0:
            failures.append(f"{p.name} (pid {p.pid}) {_how(p.exitcode)}; its last message: {_last_message(path)}")
    for path in files:
        with contextlib.suppress(OSError):
            path.unlink()
    with contextlib.suppress(OSError):
        folder.rmdir()
    if failures:  # a dead worker's trial may still be RUNNING
        try:
            with storage_lock(storage if storage is not None else spec.storage):
                fail_stale(study, retry=spec.sampler != "pycma", heartbeat=False)
        except WriteError:  # no room for it either: the next run fails the trial (its worker is gone)
            if not no_room:
                raise
    if no_room:
        raise WriteError(no_room[0])
    return failures
