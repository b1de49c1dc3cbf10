"""Rollouts of the experiments as plain, picklable tasks, run in a process pool.

A `RolloutTask` says everything one rollout needs (gains, initial state,
duration, slope, actuation, pushes, the controller's model draw); `execute`
runs it and returns a `RolloutSummary` (status, metrics, the strike events
and the trajectory, full or every 10 ms). `run_batch` runs many tasks in a
`concurrent.futures.ProcessPoolExecutor` (spawn) with a tqdm bar; a task that
raises becomes a summary with status 'error' (counted as a fall), it never
ends the batch.
"""
from __future__ import annotations

import functools
import logging
import math
import multiprocessing
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

import numpy as np

import walktune
from walktune.config import load_initial_states
from walktune.controller.model_error import ControllerModel
from walktune.progress import progress_bar
from walktune.sim.result import WALKED as _WALKED
from walktune.sim.status import Status
from walktune.processes import stop_pool_now

log = logging.getLogger(__name__)

__all__ = [
    "ModelDraw",
    "RolloutTask",
    "RolloutSummary",
    "default_biped",
    "execute",
    "find_run",
    "run_batch",
    "start_task",
    "COARSE_DT",
    "WALKED",
]

#: Sampling step of a 'coarse' trace, s.
COARSE_DT = 0.01
#: Statuses that are not falls (`RolloutResult.fell` is False for them).
WALKED = _WALKED


@dataclass(frozen=True)
class ModelDraw:
    """The controller's model error of one run (Fig. 12): the multipliers of
    `walktune.ControllerModel.perturbed(sigma, seed)`; sigma dimensionless."""

    sigma: float
    seed: int

    def model(self):
        return ControllerModel.perturbed(self.sigma, self.seed)


@dataclass(frozen=True)
class RolloutTask:
    """One rollout.

    label: free text (used in logs and the report); gains: `walktune.Gains`;
    q0: (9,) initial configuration (model.md order, m and rad);
    touching: the contact points the simulator settles q0 on (None: its
    default, all four foot points); qdot0: (9,) initial velocity (None: at
    rest); duration: s; slope: rad, positive
    uphill; actuation: 'ideal' | 'joints'; pushes: `walktune.Push` windows;
    model: the controller's model draw or None (exact model); keep: 'full'
    (every sample), 'coarse' (every COARSE_DT) or 'none' (no trajectory);
    pd_check: evaluate the smallest eigenvalue of the controller's M
    (M(q) * M_scale element-wise) at the trajectory samples every COARSE_DT;
    terrain: a `walktune.ground.Terrain` or None (the line of slope).
    robot: a `walktune.robot.RobotProfile` or None (the paper's world).
    friction: the feet's Coulomb coefficient mu (None: the robot's friction_mu, else inf: no slip).
    """

    label: str
    gains: Any
    q0: tuple[float, ...]
    duration: float
    actuation: str
    touching: tuple[str, ...] | None = None
    qdot0: tuple[float, ...] | None = None
    slope: float = 0.0
    pushes: tuple[Any, ...] = ()
    model: ModelDraw | None = None
    keep: str = "full"
    pd_check: bool = False
    terrain: Any = None
    robot: Any = None
    friction: float | None = None

    def __post_init__(self) -> None:
        if self.keep not in ("full", "coarse", "none"):
            raise ValueError(f"RolloutTask.keep = {self.keep!r}: expected 'full', 'coarse' or 'none'")
        object.__setattr__(self, "q0", tuple(float(v) for v in self.q0))
        if self.qdot0 is not None:
            object.__setattr__(self, "qdot0", tuple(float(v) for v in self.qdot0))


@dataclass(frozen=True)
class RolloutSummary:
    """What one rollout left: status ('walking', 'stalled', 'fell', ...,
    or 'error' when the rollout raised), reason, t_end (s), metrics (the
    simulator's dict, see `walktune.sim.metrics`), strikes (the 'strike'
    events: t, detail, post-impact q and qdot), t (N,), q (N, 9),
    qdot (N, 9) (empty when keep='none'), pd_min (smallest eigenvalue of
    the controller's M along the samples, kg m^2 units mixed; NaN when not
    checked)."""

    label: str
    status: str
    reason: str
    t_end: float
    metrics: dict[str, Any]
    strikes: tuple[Any, ...] = ()
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 9)))
    qdot: np.ndarray = field(default_factory=lambda: np.zeros((0, 9)))
    pd_min: float = math.nan

    @property
    def fell(self) -> bool:
        """True for falls, divergence, chattering, budget and errors."""
        return self.status not in WALKED

    @property
    def walked(self) -> bool:
        """True when the biped walked the whole run (status 'walking')."""
        return self.status == Status.WALKING

    @property
    def walked_speed(self) -> float:
        """The mean forward speed metric, m/s, when the run walked the whole run; NaN otherwise."""
        return self.metric("speed") if self.walked else math.nan

    def metric(self, key: str) -> float:
        """A numeric metric, NaN when absent or not a number."""
        value = self.metrics.get(key)
        try:
            return float(value)
        except (TypeError, ValueError):
            return math.nan


def find_run(runs, key: str, mode: str, *, key_of, what: str):
    """The run of `runs` whose key_of(run) is `key` in `mode`; KeyError naming `what` otherwise."""
    for run in runs:
        if key_of(run) == key and run.mode == mode:
            return run
    raise KeyError(f"{what}: no run of {key!r} in mode '{mode}'")


@functools.lru_cache(maxsize=1)
def default_biped():
    """The default biped (Table I), built once per process."""
    return walktune.Biped.default()


def start_task(label: str, gains: Any, initial: str, actuation: str, duration: float, keep: str = "full"
               ) -> RolloutTask:
    """The rollout of `gains` from the named initial state (configs/initial_states.yaml) at rest, settled on
    level ground by the contact points that state lists, for `duration` s."""
    state = load_initial_states()[initial]
    return RolloutTask(label, gains, tuple(np.asarray(state.q, float)), duration, actuation,
                       touching=tuple(state.contact) or None, keep=keep)


def _subsample(t: np.ndarray, every: float) -> np.ndarray:
    """Indices of the first sample at or after each multiple of `every` (and the last)."""
    if t.size == 0:
        return np.zeros(0, dtype=int)
    grid = np.arange(t[0], t[-1] + 1e-12, every)
    idx = np.unique(np.minimum(np.searchsorted(t, grid - 1e-12), t.size - 1))
    return np.unique(np.r_[idx, t.size - 1])


def controller_mass_min_eig(biped, q: np.ndarray, M_scale: np.ndarray) -> float:
    """min over the rows of q (N, 9) of the smallest eigenvalue of
    M(q_k) * M_scale (element-wise), the mass matrix eq. (15) uses."""
    low = math.inf
    for qk in np.atleast_2d(q):
        low = min(low, float(np.linalg.eigvalsh(biped.mass_matrix(qk) * M_scale)[0]))
    return low


def execute(task: RolloutTask) -> RolloutSummary:
    """Run one task; never raises (an exception becomes status 'error')."""
    try:
        return _execute(task)
    except Exception as exc:  # a failed run is status 'error' (never a fall), never the end of a batch
        log.warning("%s: rollout raised %s: %s", task.label, type(exc).__name__, exc)
        return RolloutSummary(task.label, Status.ERROR, f"{type(exc).__name__}: {exc}", 0.0, {"status": Status.ERROR})


def _execute(task: RolloutTask) -> RolloutSummary:
    biped = default_biped()
    model = task.model.model() if task.model is not None else None
    kwargs = {"touching": task.touching} if task.touching else {}
    res = walktune.simulate(
        biped,
        task.gains,
        np.asarray(task.q0, float),
        qdot0=None if task.qdot0 is None else np.asarray(task.qdot0, float),
        duration=task.duration,
        slope=task.slope,
        actuation=task.actuation,
        pushes=task.pushes,
        controller_model=model,
        robot=task.robot,
        friction=task.friction,
        **kwargs,
        **({"terrain": task.terrain} if task.terrain is not None else {}),
    )
    pd_min = math.nan
    coarse = _subsample(res.t, COARSE_DT)
    if task.pd_check and model is not None and res.t.size:
        pd_min = controller_mass_min_eig(biped, res.q[coarse], np.asarray(model.M_scale, float))
    if task.keep == "full":
        t, q, qd = res.t, res.q, res.qdot
    elif task.keep == "coarse":
        t, q, qd = res.t[coarse], res.q[coarse], res.qdot[coarse]
    else:
        t, q, qd = np.zeros(0), np.zeros((0, 9)), np.zeros((0, 9))
    strikes = tuple(e for e in res.events if e.kind == "strike")
    return RolloutSummary(
        label=task.label,
        status=res.status,
        reason=res.reason,
        t_end=float(res.t_end),
        metrics=dict(res.metrics),
        strikes=strikes,
        t=np.array(t),
        q=np.array(q),
        qdot=np.array(qd),
        pd_min=pd_min,
    )


def _error_summary(task: RolloutTask, exc: BaseException) -> RolloutSummary:
    log.warning("%s: worker failed with %s: %s", task.label, type(exc).__name__, exc)
    return RolloutSummary(task.label, Status.ERROR, f"{type(exc).__name__}: {exc}", 0.0, {"status": Status.ERROR})


def _run_pool(tasks, indices, workers, out, bar, last: bool) -> list[int]:
    """Run tasks[indices] in a spawn pool, filling `out`; returns the indices
    whose worker died (BrokenProcessPool), or [] when `last` (they become
    errors)."""
    broken: list[int] = []
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(indices)), mp_context=ctx)
    try:
        futures = {pool.submit(execute, tasks[i]): i for i in indices}
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                out[i] = fut.result()
            except BrokenProcessPool as exc:
                if last:
                    out[i] = _error_summary(tasks[i], exc)
                else:
                    broken.append(i)
                    continue
            except Exception as exc:  # e.g. a task that cannot be pickled: that run is an error, never a fall
                out[i] = _error_summary(tasks[i], exc)
            bar.update()
    except BaseException:
        # SIGINT/SIGTERM (walktune.interrupt) or Ctrl-C: stop now, not after the runs in flight
        stop_pool_now(pool)
        raise
    pool.shutdown()
    return sorted(broken)


def run_batch(tasks: Sequence[RolloutTask], workers: int = 1, progress: bool = False,
              desc: str = "rollouts") -> list[RolloutSummary]:
    """Run the tasks; returns their summaries in task order.

    workers: processes (1: in this process, no pool); progress: show
    progress on stderr (walktune.progress: a live bar on a terminal, lines
    when piped). A task that raises, or whose worker dies, gives a summary
    with status 'error'.
    """
    tasks = list(tasks)
    if workers < 1:
        raise ValueError(f"run_batch: workers = {workers!r}: expected >= 1")
    out: list[RolloutSummary | None] = [None] * len(tasks)
    bar = progress_bar(total=len(tasks), desc=desc, unit="run", enabled=progress)
    try:
        if workers == 1 or len(tasks) <= 1:
            for i, task in enumerate(tasks):
                out[i] = execute(task)
                bar.update()
        else:
            pending = list(range(len(tasks)))
            for attempt in range(2):  # a dead worker breaks the pool: its unfinished runs get one more pool
                pending = _run_pool(tasks, pending, workers, out, bar, last=attempt == 1)
                if not pending:
                    break
    finally:
        bar.close()
    return [s if s is not None else _error_summary(t, RuntimeError("not run")) for s, t in zip(out, tasks)]
