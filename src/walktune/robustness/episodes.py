"""Episodes: a gait walking on its own terrain draw with its own noise draw
until it falls or has taken K steps.

An `Episode` names everything one walk needs: the gains, the start (an
initial state of configs/initial_states.yaml, and whether the episode starts
on the gait settled from it, 'walking', the default, or at rest in it,
'rest': `walktune.robustness.start`), the terrain spec and the seed
of its draw, the robot profile and the seed of its sensor noise, optionally
the controller's model error (Fig. 12's draw) and pushes, and K
(`max_steps`). `walk(episode)` carries it out with the real simulator:
chained rollouts of `CHUNK` s (an episode's `chunk`), each one starting from the state where the
previous one ended (the same world x, so the same terrain under the feet;
the contact points that were held at the end are the ones it starts on),
until a rollout does not walk or the steps reach K. From a walking start
the first rollout starts from the settled gait's state placed on the
terrain (`walktune.robustness.start.place_on`); the steps are counted from
there (the settle walk's steps are not the episode's). A gait that has no
walking start (it does not walk on flat ground from rest) fails its
episodes at 0 steps with the cause 'no walking start: ...'.

A step is a strike event (a foot lands after its swing: the heel strike of
the walking gaits) of the other foot than the last step's, landing ahead of
the standing foot (its heel in front of the other heel along x): a foot
that bounces, or stumbles back, is not a step (`step_times`, from
`walktune.sim.landings`: the rollouts' `steps` metric counts the same steps). An episode that reached K steps is censored at K; any
other end is a failure, its cause the rollout's status and reason (a fall:
the torso too low or a knee on the ground; a stall: it stopped walking, or
took no step for `MAX_STEP_PERIOD` s once it had stepped, `stall_of`;
divergence, chattering; an exception is an 'error'). The steps of a failed
episode are the strikes before its end.

Seeds: episode i of a run with seed SEED draws from
numpy.random.SeedSequence(SEED, spawn_key=(i,)) (the i-th child of
SeedSequence(SEED).spawn): its terrain, noise, model-error and push seeds
are that sequence's first four 32-bit words (`episode_seeds`). So an
episode's draws depend only on SEED and i, never on the number of worker
processes or on the order in which they finish.

Kernels: every episode runs on the optimized generic library of each
kernel variant (`walktune.sim.kernels.Kernels.pinned`: no -O0 stand-in, no
mode-specialized library), whatever this machine's cache holds when a
worker starts: -O0, optimized and specialized code agree to round-off
only, and on rough ground a round-off grows into another walk, so without
the pin the same seed could give other episodes in a process started later
(the result with WALKTUNE_SPECIALIZE=0 is the same).

`run_episodes` runs many in a process pool (spawn) and yields each
result as it finishes; the walker is injectable (a picklable callable
Episode -> EpisodeResult: `walktune.testing.bernoulli.BernoulliWalker` in the
tests).

What the simulator has decides what an episode can randomise: terrain other
than 'flat' needs `walktune.ground.terrain`, a robot profile needs
`walktune.robot`; without them `episode_problem` says so in one line.
"""
from __future__ import annotations

import contextlib
import functools
import logging
import multiprocessing
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Any

import numpy as np

import walktune
from walktune import interrupt
from walktune.config import load_initial_states
from walktune.ground.terrain import parse_terrain
from walktune.plant.variant import VARIANTS
from walktune.processes import stop_pool_now
from walktune.robot import load_robot
from walktune.robustness.start import STARTS, NoGait, place_on, walking_start
from walktune.sim.landings import step_times
from walktune.sim.result import WALKED, Push

__all__ = ["CHUNK", "MAX_STEP_PERIOD", "Episode", "EpisodeResult", "Walker", "episode_problem", "episode_seeds",
           "episode_start", "make_episodes", "randomised", "run_episodes", "stall_of", "start_problem", "step_times",
           "walk"]

log = logging.getLogger(__name__)

#: s: simulated time of one rollout of an episode's chain (long: a rollout's set-up, kernel look-ups and
#: result assembly are paid once per chunk; short enough that its event budget, 5000, is never near)
CHUNK = 100.0
#: s: an episode whose steps take longer than this each, on average, has
#: stopped walking (its simulated-time budget is max_steps x this); so has one
#: that takes no step for this long once it has stepped (`stall_of`)
MAX_STEP_PERIOD = 3.0
_FOOT_BITS = ((0, "toe_r"), (1, "heel_r"), (2, "toe_l"), (3, "heel_l"))


def episode_seeds(seed: int, index: int) -> tuple[int, int, int, int]:
    """(terrain, noise, model error, push) seeds of episode `index` of a run
    with `seed` (module docstring)."""
    words = np.random.SeedSequence(int(seed), spawn_key=(int(index),)).generate_state(4)
    return tuple(int(w) for w in words)  # type: ignore[return-value]


@dataclass(frozen=True)
class Episode:
    """One episode (module docstring).

    index: its number in the run; gains: `walktune.Gains`; initial: an
    initial state's name (at rest, settled on the contact points it names);
    start: 'walking' (on the gait settled from `initial` on flat ground,
    `walktune.robustness.start`) or 'rest' (from `initial` itself);
    actuation: 'joints' | 'ideal'; terrain: a terrain spec without its seed
    ('flat', 'rough:sigma=S,corr=L', ...: `walktune.ground.terrain`);
    terrain_seed: the seed of its draw; robot: a robot profile's name or file
    (None: the paper's perfect controller); noise_seed: the seed of the
    profile's sensor noise; model_sigma: the relative model error of Fig. 12
    (0: the exact model), drawn with model_seed; pushes: `Push` windows at
    episode times (s); max_steps: K, steps; chunk: s of one rollout of the
    chain (`CHUNK`).
    """

    index: int
    gains: Any
    initial: str
    max_steps: int
    actuation: str = "joints"
    terrain: str = "flat"
    terrain_seed: int = 0
    robot: str | None = None
    noise_seed: int = 0
    model_sigma: float = 0.0
    model_seed: int = 0
    pushes: tuple[Push, ...] = ()
    start: str = "walking"
    chunk: float = CHUNK
    friction: float | None = None


@dataclass(frozen=True)
class EpisodeResult:
    """What one episode did. index; steps: completed steps (K when
    censored); fell: True when it ended before K steps; cause: '' when
    censored, else the status and the reason without its time ('fell: torso
    centre of mass too low', 'stalled: stopped walking', 'error: ...');
    t_end: s walked; distance: m along x; rollouts: the chained rollouts."""

    index: int
    steps: int
    fell: bool
    cause: str
    t_end: float
    distance: float
    rollouts: int


#: A walker: carries out one episode.
Walker = Callable[[Episode], EpisodeResult]


def make_episodes(*, gains: Any, initial: str, episodes: int, max_steps: int, seed: int, actuation: str = "joints",
                  terrain: str = "flat", robot: str | None = None, model_sigma: float = 0.0,
                  push_force: float = 0.0, push_duration: float = 0.2, push_window: tuple[float, float] = (0.0, 0.0),
                  first: int = 0, start: str = "walking", chunk: float = CHUNK,
                  friction: float | None = None) -> list[Episode]:
    """Episodes first .. first + episodes - 1 of a run with `seed` (their
    seeds: `episode_seeds`); start: 'walking' or 'rest', chunk: s, friction: mu or None (`Episode`). push_force (N, + forward): when not 0, one push of
    push_duration s on the torso at a time drawn uniformly in push_window
    (s) with the episode's push seed."""
    if start not in STARTS:
        raise ValueError(f"start = {start!r}: expected one of {', '.join(STARTS)}")
    out = []
    for i in range(first, first + episodes):
        t_seed, n_seed, m_seed, p_seed = episode_seeds(seed, i)
        pushes: tuple[Push, ...] = ()
        if push_force:
            at = float(np.random.default_rng(p_seed).uniform(*push_window))
            pushes = (Push(t_start=at, duration=float(push_duration), fx=float(push_force)),)
        out.append(Episode(index=i, gains=gains, initial=initial, max_steps=int(max_steps), actuation=actuation,
                           terrain=terrain, terrain_seed=t_seed, robot=robot, noise_seed=n_seed,
                           model_sigma=float(model_sigma), model_seed=m_seed, pushes=pushes, start=start,
                           chunk=float(chunk), friction=friction))
    return out


def episode_problem(*, terrain: str, robot: str | None) -> str | None:
    """What is wrong with an episode's terrain spec or robot profile (one line), or None.
    Checks the terrain spec and the robot profile by loading them once: a rough spec without its
    seed= (each episode draws its own), a profile that loads, and a sampled controller (or noisy
    sensors) only on the ground line (`RobotProfile.sampled_problem`)."""
    kind = terrain.partition(":")[0].strip().lower()
    if terrain != "flat":
        seeds = [o.strip() for o in terrain.partition(":")[2].split(",") if o.strip().startswith("seed")]
        if kind == "rough" and seeds:
            return (f"terrain {terrain!r}: {seeds[0]}: leave the seed out: each episode draws its own terrain,"
                    " seeded from the run's seed")
        drawn = _with_seed(terrain, 0)  # a draw's spec: its seed= is each episode's own (`_with_seed`)
        try:
            parse_terrain(drawn)
        except (ValueError, TypeError) as exc:
            # parse_terrain names the spec it read, the draw's: name the spec as given, once
            detail = " ".join(str(exc).split()).removeprefix(f"terrain {drawn!r}: ")
            return f"terrain {terrain!r}: {detail}"
    if robot is not None:
        try:
            profile = load_robot(robot)
        except (ValueError, TypeError, OSError) as exc:
            return f"robot {robot!r}: {' '.join(str(exc).split())}"
        problem = profile.sampled_problem(terrain=terrain)
        if problem is not None:
            return f"robot {robot!r}: {problem}"
    return None


def randomised(*, terrain: str, robot: str | None, model_sigma: float, pushes: bool = False) -> bool:
    """True when episodes with these settings differ from each other: rough
    terrain, a robot profile with noisy sensors, a model error or random
    pushes. Otherwise every episode is the same walk, and the estimator's
    independent trials are copies of one."""
    if terrain.startswith("rough") or model_sigma > 0 or pushes:
        return True
    if robot is not None:
        sensors = getattr(load_robot(robot), "sensors", None)
        return sensors is not None and not getattr(sensors, "exact", True)
    return False


def _with_seed(terrain: str, seed: int) -> str:
    """The terrain spec of one draw: the spec with seed=SEED (a spec of a kind without a seed is kept)."""
    if terrain.startswith("rough"):
        kind, _, opts = terrain.partition(":")
        kept = [o for o in opts.split(",") if o and not o.strip().startswith("seed=")]
        return f"{kind}:{','.join(kept + [f'seed={int(seed)}'])}"
    return terrain


@functools.lru_cache(maxsize=1)
def _biped() -> Any:
    return walktune.Biped.default()


@functools.lru_cache(maxsize=8)
def _contacts_of(initial: str) -> tuple[str, ...]:
    return tuple(load_initial_states()[initial].contact)


def _world(episode: Episode) -> dict[str, Any]:
    """The keyword arguments of `simulate` that the episode's terrain and
    robot (and its friction) add (nothing for flat ground and the perfect controller)."""
    kwargs: dict[str, Any] = {}
    if episode.friction is not None:
        kwargs["friction"] = episode.friction
    if episode.terrain != "flat":
        kwargs["terrain"] = parse_terrain(_with_seed(episode.terrain, episode.terrain_seed))
    if episode.robot is not None:
        kwargs["robot"] = load_robot(episode.robot)
    return kwargs


def _chunk_pushes(pushes: Sequence[Push], t0: float, t1: float) -> tuple[Push, ...]:
    """The parts of `pushes` (episode times) within [t0, t1), in the chunk's own time."""
    out = []
    for p in pushes:
        a, b = max(p.t_start, t0), min(p.t_start + p.duration, t1)
        if b > a + 1e-12:
            out.append(Push(t_start=a - t0, duration=b - a, fx=p.fx, fy=p.fy))
    return tuple(out)


def _cause(status: str, reason: str) -> str:
    """'STATUS: REASON' without the reason's time ('fell: torso centre of mass too low')."""
    text = reason.split(" at t = ")[0].strip()
    return f"{status}: {text}" if text else str(status)


@functools.lru_cache(maxsize=1)
def _canonical_kernels() -> frozenset[str]:
    """The names of the optimized generic libraries of every kernel variant (module docstring), once
    per process (each name hashes the build's inputs)."""
    # deferred: keeps the code generator's modules (~30 ms) out of processes that only build or fake episodes
    from walktune.codegen.names import library_path

    biped = _biped()
    return frozenset(library_path(biped, v).name for v in VARIANTS)


def _pinned() -> Any:
    """`Kernels.pinned` to the canonical kernels, or nothing when they are pinned already (a walk's own start)."""
    # deferred: keeps the kernel stack (~40 ms) out of processes that only build or fake episodes (the fake CLI)
    from walktune.sim.kernels import Kernels

    names = _canonical_kernels()
    return contextlib.nullcontext() if Kernels._pin == names else Kernels.pinned(names)


def walk(episode: Episode, *, keep: list[tuple[float, Any]] | None = None) -> EpisodeResult:
    """Carry out one episode with the real simulator (module docstring). keep: a list that gets
    (episode time s at which it began, RolloutResult) of every rollout of the chain
    (`walktune.robustness.precursors.walk_recorded`)."""
    with _pinned():
        return _walk(episode, keep=keep)


def episode_start(episode: Episode) -> Any:
    """The walking start of an episode's gait (`walktune.robustness.start.walking_start`, on the
    pinned kernels of `walk`: the same start in every process); NoGait when it has none."""
    with _pinned():
        return walking_start(gains=episode.gains, initial=episode.initial, actuation=episode.actuation,
                             robot=episode.robot)


def start_problem(episode: Episode) -> str | None:
    """Why the episode's gait has no walking start (one line), or None (also for a start at rest).
    Computes the start (once per process: the episodes of this process reuse it)."""
    if episode.start != "walking":
        return None
    try:
        episode_start(episode)
    except NoGait as exc:
        return str(exc)
    return None


def _walk(episode: Episode, *, keep: list[tuple[float, Any]] | None = None) -> EpisodeResult:
    biped = _biped()
    world = _world(episode)
    model = None
    if episode.model_sigma > 0:
        model = walktune.ControllerModel.perturbed(episode.model_sigma, episode.model_seed)
    last: str | None = None
    if episode.start == "walking":
        try:
            start = episode_start(episode)
        except NoGait as exc:
            return EpisodeResult(episode.index, 0, True, str(exc), 0.0, 0.0, 0)
        q = place_on(start, world.get("terrain"), biped)
        qd, touching, last = start.qdot.copy(), start.touching, start.foot
    else:
        q = walktune.initial_state(episode.initial, biped)
        qd = np.zeros(9)
        touching = _contacts_of(episode.initial) or None
    steps, t0, x0, rollouts = 0, 0.0, float(q[0]), 0
    since = 0.0 if episode.start == "walking" else None  # the last step's time (the walking start is a strike)
    budget = episode.max_steps * MAX_STEP_PERIOD
    k = 0
    while True:
        kwargs = dict(world)
        if episode.robot is not None:
            kwargs["seed"] = int(np.random.SeedSequence(episode.noise_seed, spawn_key=(k,)).generate_state(1)[0])
        res = walktune.simulate(biped, episode.gains, q, qdot0=qd, duration=episode.chunk, actuation=episode.actuation,
                                pushes=_chunk_pushes(episode.pushes, t0, t0 + episode.chunk), controller_model=model,
                                touching=touching, **kwargs)
        rollouts += 1
        k += 1
        if keep is not None:
            keep.append((t0, res))
        strikes, last = step_times(biped, res.events, last)
        distance = float(res.q[-1, 0] - x0) if res.t.size else 0.0
        stall = stall_of([t0 + t for t in strikes], since=since, end=t0 + res.t_end)
        walked = stall[0] if stall is not None else len(strikes)
        if steps + walked >= episode.max_steps:
            t_k = strikes[episode.max_steps - steps - 1]
            return EpisodeResult(episode.index, episode.max_steps, False, "", t0 + t_k, distance, rollouts)
        if stall is not None:
            return EpisodeResult(episode.index, steps + walked, True,
                                 f"stalled: no step in {MAX_STEP_PERIOD:g} s", stall[1], distance, rollouts)
        steps += len(strikes)
        since = t0 + strikes[-1] if strikes else since
        if res.status not in WALKED or res.status == "stalled":
            return EpisodeResult(episode.index, steps, True, _cause(res.status, res.reason), t0 + res.t_end,
                                 distance, rollouts)
        t0 += res.t_end
        if t0 >= budget:
            return EpisodeResult(episode.index, steps, True,
                                 f"stalled: {steps} steps in {t0:g} s (slower than one step per"
                                 f" {MAX_STEP_PERIOD:g} s)", t0, distance, rollouts)
        q, qd = res.q[-1].copy(), res.qdot[-1].copy()
        act = int(res.active[-1])
        touching = tuple(name for bit, name in _FOOT_BITS if act >> bit & 1) or None


def stall_of(strikes, *, since: float | None, end: float) -> tuple[int, float] | None:
    """(steps taken before it, s) of the first stretch of more than `MAX_STEP_PERIOD` s without a step in one
    chunk of an episode, or None: between the chunk's step times `strikes` (episode time, s, ascending), from
    the last step before them (`since`; None before the episode's first step) and to the chunk's end (`end`, s).
    A robot that stands still is seen stalled within the chunk (the rollout's own stall test reads only its
    metrics window), at the last step's time + MAX_STEP_PERIOD."""
    prev = since
    for i, t in enumerate(strikes):
        if prev is not None and t - prev > MAX_STEP_PERIOD:
            return i, prev + MAX_STEP_PERIOD
        prev = t
    if prev is not None and end - prev > MAX_STEP_PERIOD:
        return len(strikes), prev + MAX_STEP_PERIOD
    return None


def _walk_safely(walker: Walker, episode: Episode) -> EpisodeResult:
    """walker(episode); an exception is an 'error' episode (a failure with its
    text), never the end of the run. SIGINT/SIGTERM (KeyboardInterrupt) pass."""
    try:
        return walker(episode)
    except Exception as exc:
        signum = interrupt.requested()
        if signum is not None or isinstance(exc.__context__, KeyboardInterrupt):  # CasADi's SystemError
            raise interrupt.Interrupted(signum if signum is not None else 2) from exc
        log.warning("episode %d raised %s: %s", episode.index, type(exc).__name__, exc)
        return EpisodeResult(episode.index, 0, True, f"error: {type(exc).__name__}: {' '.join(str(exc).split())}",
                             0.0, 0.0, 0)


def run_episodes(episodes: Iterable[Episode], *, workers: int = 1, walker: Walker | None = None
                 ) -> Iterator[EpisodeResult]:
    """Yield the result of every episode as it finishes (in any order; each
    result carries its index). workers: processes (1: in this process);
    walker: default `walk`. A SIGINT/SIGTERM (`walktune.interrupt`) raised
    while waiting ends the pool and its processes at once, then propagates:
    the results yielded before it are what was measured."""
    walker = walk if walker is None else walker
    todo = list(episodes)
    if workers <= 1 or len(todo) <= 1:
        for episode in todo:
            yield _walk_safely(walker, episode)
        return

    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(todo)), mp_context=ctx)
    try:
        # at most 2 x workers in flight: an interrupt leaves little queued work behind
        queue = iter(todo)
        running = {}
        for episode in queue:
            running[pool.submit(_walk_safely, walker, episode)] = episode
            if len(running) >= 2 * workers:
                break
        while running:
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            for fut in done:
                episode = running.pop(fut)
                try:
                    result = fut.result()
                except Exception as exc:  # a dead worker: that episode is an error, the run goes on
                    result = EpisodeResult(episode.index, 0, True, f"error: {type(exc).__name__}: {exc}", 0.0, 0.0, 0)
                yield result
                nxt = next(queue, None)
                if nxt is not None:
                    try:
                        running[pool.submit(_walk_safely, walker, nxt)] = nxt
                    except BrokenProcessPool as exc:  # the pool died: the episodes left are errors
                        for rest in [nxt, *queue]:
                            yield EpisodeResult(rest.index, 0, True, f"error: {type(exc).__name__}: {exc}",
                                                0.0, 0.0, 0)
    except BaseException:
        stop_pool_now(pool)
        raise
    pool.shutdown()

