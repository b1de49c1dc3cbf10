"""The simulator's handle on its compiled kernels: load, pin, record.

One generic library per kernel variant (`walktune.plant.variant.VARIANTS`)
serves every contact mode: the active constraints enter as 0/1 flags that
mask the rows of eq. (3), so one C library per variant (generated once per
biped by `walktune.codegen`, only for the variants a rollout uses, and
cached on disk) covers all 64 modes.

Each library also holds the adaptive driver (`walktune/codegen/driver.c`:
Dormand-Prince 5(4) with error control and event location,
`walktune.sim.adaptive`). For each contact mode a rollout visits, a library
specialized to that mode (its flags as constants: the masked rows drop out,
about 2.6x fewer operations per evaluation; a friction variant's mode also
has its feet's slip signs as constants) is compiled by a detached
background process (`walktune.codegen.specialize`) and used from the next
process start or `Kernels.refresh_all` on; until then the generic kernels
serve (WALKTUNE_SPECIALIZE=0: no background compiler at all, the optimized
generic libraries compiled at once). Which libraries ran can be recorded
and pinned (`Kernels.recording`, `Kernels.pinned`): a tuning trial records
them, and `export --check` runs the same (`walktune.tuning.scored_by`).

The cache folder is private and every library in it sealed and checked
before it is loaded (`walktune.codegen.cache`).
"""
from __future__ import annotations

import contextlib
import fcntl
import sys
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any

import casadi as ca
import numpy as np

from walktune.codegen.cache import private_dir, touch, valid
from walktune.codegen.names import KINDS, foreign, library_path, special_name
from walktune.codegen.toolchain import CFLAGS, QUICK, QUICK_FLAGS, specialize
from walktune.errors import ConfigError
from walktune.plant.variant import VARIANTS
from walktune.sim.adaptive import Driver

__all__ = ["Kernel", "Kernels"]


@dataclass
class Kernel:
    """A compiled function called through a CasADi function buffer.

    `args` and `res` are numpy arrays whose memory the buffer reads and
    writes; call `run()` after filling `args`. No per-call conversion.
    """

    fn: ca.Function
    args: list[np.ndarray]
    res: list[np.ndarray]
    _buf: object
    _eval: Callable[[], object]

    @classmethod
    def of(cls, fn: ca.Function) -> Kernel:
        buf, ev = fn.buffer()
        args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        res = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        for i, a in enumerate(args):
            buf.set_arg(i, memoryview(a))  # type: ignore[call-arg, arg-type]  # (casadi's stub: a size too)
        for i, r in enumerate(res):
            buf.set_res(i, memoryview(r))  # type: ignore[call-arg, arg-type]  # (casadi's stub: a size too)
        return cls(fn, args, res, buf, ev)

    def run(self) -> None:
        self._eval()


class Kernels:
    """The compiled kernels of one biped: one library per variant, built
    lazily (only the variants a rollout uses), cached on disk; several
    processes starting at once compile each library once (a file lock)."""

    _loaded: dict[str, Kernels] = {}
    #: s spent compiling in this process (rollouts exclude it from their wall budget)
    compile_seconds: float = 0.0
    #: the names of the libraries whose kernels ran, while `recording`
    _used: set[str] | None = None
    #: while `pinned`: the only libraries that may run (names, `recording`'s record)
    _pin: frozenset[str] | None = None
    #: while > 0 (`deferring_special`): `request_special` keeps the requests, queues nothing
    _deferred: int = 0
    #: the background compilers of optimized generic libraries kept for the end of `deferring_special`
    #: (`walktune.codegen.build.spawn_later`'s items)
    _later: list[tuple[Any, ...]] = []

    @classmethod
    @contextlib.contextmanager
    def recording(cls) -> Iterator[set[str]]:
        """Collect the names of the libraries whose kernels run inside (a set):
        which kernels scored a result (generic -O0 or optimized, and the
        contact modes run on specialized ones). The same names, `pinned`,
        reproduce the result bit for bit on this machine."""
        outer, cls._used = cls._used, set()
        try:
            yield cls._used
        finally:
            used = cls._used
            cls._used = outer
            if outer is not None:
                outer |= used

    @classmethod
    @contextlib.contextmanager
    def pinned(cls, names: Iterable[str]) -> Iterator[None]:
        """Run exactly the libraries `names` (a `recording`'s record) inside:
        a variant's generic library of the recorded kind (-O0 or optimized),
        the specialized library for exactly the recorded modes (the generic
        one for the others), each built now if missing. Raises ConfigError
        first if a name is not one this machine builds (`foreign`)."""
        names = frozenset(names)
        bad = foreign(names)
        if bad:
            raise ConfigError(f"kernels {', '.join(sorted(bad)[:3])}{' ...' if len(bad) > 3 else ''}: not built by "
                              "this machine's walktune, compiler, CPU and casadi, so they cannot be run here")
        outer, cls._pin = cls._pin, names
        try:
            yield
        finally:
            cls._pin = outer

    @classmethod
    @contextlib.contextmanager
    def deferring_special(cls) -> Iterator[None]:
        """Queue no specialized library inside (the requests are kept), and the kept ones at its end: for a
        caller that waits on compiles of its own (the cycle optimiser's lane libraries) and never switches to
        the specialized kernels that appear while it runs (no `refresh_all`), so that their background compiler
        does not compete with it for the cores. Likewise the optimized generic libraries of a variant compiled
        inside at -O0 first: their background compilers start at its end (a process keeps the -O0 library it
        loaded first: `refresh`). Rollouts inside run the same kernels as without it."""
        cls._deferred += 1
        try:
            yield
        finally:
            cls._deferred -= 1
            if not cls._deferred:
                for ks in list(cls._loaded.values()):
                    ks.request_special()
                later, cls._later = cls._later, []
                if later:
                    # imported here: the code generator loads only when a library is missing (start-up speed)
                    from walktune.codegen.build import spawn_later

                    spawn_later(later)
                cls._respawn_pending()

    @classmethod
    def _respawn_pending(cls) -> None:
        """Start the background compiler of every optimized generic library still missing (none running)."""
        pending = [(ks, v, so) for ks in cls._loaded.values() for v, so in ks.pending.items() if not valid(so)]
        if pending:
            from walktune.codegen.background import building  # imported here: start-up speed

            for ks, v, so in pending:
                if not building(so):
                    ks._respawn(v, so, fcntl)

    @classmethod
    def _note(cls, so: Path) -> None:
        if cls._used is not None:
            cls._used.add(so.name)

    def __init__(self, biped: Any):
        self.biped = biped
        self.fns: dict[Path, dict[str, ca.Function]] = {}
        self.paths: dict[str, Path] = {}
        #: variant -> optimized library not yet compiled (its -O0 one is loaded)
        self.pending: dict[str, Path] = {}
        self._drivers: dict[Path, Driver] = {}
        #: (variant, flags bytes, then a friction variant's slip signs' bytes) -> (library path, Driver or None)
        self._special: dict[tuple[str, bytes], tuple[Path, Driver | None]] = {}
        #: the same keys -> (variant, flags, slip signs or None, library path)
        self._requests: dict[tuple[str, bytes], tuple[str, np.ndarray, np.ndarray | None, Path]] = {}

    @classmethod
    def for_biped(cls, biped: Any) -> Kernels:
        key = repr(biped.params)
        if key not in cls._loaded:
            cls._loaded[key] = cls(biped)
        return cls._loaded[key]

    def ensure(self, variants: Iterable[str]) -> None:
        """Load the libraries of `variants`, compiling the missing ones (in
        parallel; those in QUICK at -O0 first, optimized in the background)."""
        need = [v for v in dict.fromkeys(variants) if v not in self.paths]
        if not need:
            return
        for v in need:
            if v not in VARIANTS:
                raise ValueError(f"kernel variant {v!r}: expected one of {', '.join(VARIANTS)}")

        private_dir()
        paths = {v: library_path(self.biped, v) for v in need}
        # WALKTUNE_SPECIALIZE=0: no background compiler: the optimized libraries at once
        quick = {v: library_path(self.biped, v, QUICK_FLAGS) for v in need if v in QUICK and specialize()}
        missing = [v for v in need if not valid(paths[v]) and not (v in quick and valid(quick[v]))]
        if missing:
            # one compiler per library per machine: concurrent workers wait, then load
            with contextlib.ExitStack() as stack:
                for v in sorted(missing):  # a fixed order: no deadlock between processes
                    lock = stack.enter_context(open(paths[v].with_suffix(".lock"), "w"))
                    fcntl.flock(lock, fcntl.LOCK_EX)
                todo = [v for v in missing if not valid(paths[v]) and not (v in quick and valid(quick[v]))]
                if todo:
                    # imported here: the code generator (CasADi's C, the compiler, subprocess) loads only when a library is
                    # missing, not on a warm cache's run (start-up speed)
                    from walktune.codegen.build import compile_variants

                    t0 = time.perf_counter()
                    jobs = {v: (quick[v], QUICK_FLAGS) if v in quick else (paths[v], CFLAGS[v]) for v in todo}
                    compile_variants(self.biped, jobs, {v: (paths[v], CFLAGS[v]) for v in todo if v in quick},
                                     later=Kernels._later if Kernels._deferred else None)
                    Kernels.compile_seconds += time.perf_counter() - t0
        for v in need:
            if valid(paths[v]):
                self._load(v, paths[v])
            else:  # the -O0 library until the optimized one is there
                self._load(v, quick[v])
                self.pending[v] = paths[v]
                # imported here: the code generator (CasADi's C, the compiler, subprocess) loads only when a library is
                # missing, not on a warm cache's run (start-up speed)
                from walktune.codegen.background import building

                if not building(paths[v]) and not Kernels._deferred:  # inside: at its end (`deferring_special`)
                    self._respawn(v, paths[v], fcntl)

    def _respawn(self, v: str, so: Path, fcntl: ModuleType) -> None:
        """Start the background compiler of an optimized library again (its
        earlier one died), unless another process does."""
        # imported here: the code generator loads only when a library is missing (start-up speed)
        from walktune.codegen.background import building
        from walktune.codegen.build import respawn

        with open(so.with_suffix(".lock"), "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return
            if valid(so) or building(so):
                return
            respawn(self.biped, v, so)

    def _load(self, v: str, so: Path) -> None:
        self._functions(v, so)
        self.paths[v] = so

    def _functions(self, v: str, so: Path) -> dict[str, ca.Function]:
        """{kind: ca.Function} of a variant's library `so` (loaded once)."""
        fns = self.fns.get(so)
        if fns is None:
            touch(so)
            fns = self.fns[so] = {kind: ca.external(f"wt_{kind}_{v}", str(so)) for kind in KINDS}
        return fns

    def _library(self, v: str) -> Path:
        """The generic library of variant v that runs: the loaded one, or
        while `pinned`, the pinned one (built now if missing)."""
        self.ensure((v,))
        if Kernels._pin is None:
            return self.paths[v]
        for so, flags in ((library_path(self.biped, v), CFLAGS[v]), (library_path(self.biped, v, QUICK_FLAGS),
                                                                     QUICK_FLAGS)):
            if so.name in Kernels._pin:
                if not valid(so):
                    self._build_now(v, so, flags)
                return so
        return self.paths[v]  # not used by the pinned record: any (it does not run)

    def _build_now(self, v: str, so: Path, flags: tuple[str, ...]) -> None:
        # imported here: the code generator loads only when a library is missing (start-up speed)
        from walktune.codegen.build import compile_variants

        with open(so.with_suffix(".lock"), "a") as lock:
            fcntl.flock(lock, fcntl.LOCK_EX)
            if not valid(so):
                t0 = time.perf_counter()
                compile_variants(self.biped, {v: (so, flags)})
                Kernels.compile_seconds += time.perf_counter() - t0

    def refresh(self) -> None:
        """Switch to the optimized libraries that appeared since they were
        missing. A process keeps the libraries it loaded first (its rollouts
        stay bitwise repeatable; -O0 and optimized code agree to round-off
        only); a long-running caller may call this between independent runs
        (kernels already handed out stay)."""
        for v, so in list(self.pending.items()):
            if valid(so):
                self._load(v, so)
                del self.pending[v]

    def driver(self, variant: str) -> Driver:
        """The adaptive driver of a variant's loaded library (`walktune.sim.adaptive.Driver`)."""
        so = self._library(variant)
        d = self._drivers.get(so)
        if d is None:
            d = self._drivers[so] = Driver(so, variant)
        Kernels._note(so)
        return d

    def special_driver(self, variant: str, flags: np.ndarray, slip: np.ndarray | None = None) -> Driver | None:
        """The driver of `variant` specialized to a mode's flags (20,) (and a
        friction variant's to its slip signs (2,)), if its library was there
        when this process first asked (or at the last `refresh`), else None;
        a missing one is requested (`request_special`)."""
        key = (variant, flags.tobytes() + (b"" if slip is None else slip.tobytes()))
        if Kernels._pin is not None:
            return self._pinned_special(variant, flags, slip)
        if key not in self._special:
            so = library_path(self.biped, variant, name=special_name(variant, flags, slip))
            self._special[key] = (so, None)
            if valid(so):
                self._special[key] = (so, self._special_driver(so, variant, flags, slip))
            else:
                self._requests[key] = (variant, flags.copy(), None if slip is None else slip.copy(), so)
        so, drv = self._special[key]
        if drv is not None:
            Kernels._note(so)
        return drv

    def _pinned_special(self, variant: str, flags: np.ndarray, slip: np.ndarray | None) -> Driver | None:
        so = library_path(self.biped, variant, name=special_name(variant, flags, slip))
        if Kernels._pin is None or so.name not in Kernels._pin:
            return None
        drv = self._drivers.get(so)
        if drv is None:
            if not valid(so):
                # imported here: the code generator (CasADi's C, the compiler, subprocess) loads only when a library is
                # missing, not on a warm cache's run (start-up speed)
                from walktune.codegen.build import compile_special

                t0 = time.perf_counter()
                print(f"compiling the specialized kernels {special_name(variant, flags, slip)} that scored the "
                      "result", file=sys.stderr, flush=True)
                private_dir()
                compile_special(self.biped, variant, flags, so, slip)
                Kernels.compile_seconds += time.perf_counter() - t0
            drv = self._drivers[so] = self._special_driver(so, variant, flags, slip)
        Kernels._note(so)
        return drv

    def _special_driver(self, so: Path, variant: str, flags: np.ndarray, slip: np.ndarray | None = None) -> Driver:
        touch(so)
        return Driver(so, special_name(variant, flags, slip))

    def request_special(self) -> None:
        """Queue the requested specialized libraries (those neither there nor
        queued lately) as a job file in the cache, and start the background
        compiler unless one is running (one per cache: `walktune.codegen.specialize`); inside
        `deferring_special`, nothing (the requests are kept for its end)."""
        if Kernels._deferred:
            return
        missing = [(v, f, sl, so) for v, f, sl, so in self._requests.values() if not so.exists()]
        self._requests.clear()
        if not missing or not specialize():
            return
        # imported here: the code generator (CasADi's C, the compiler, subprocess) loads only when a library is
        # missing, not on a warm cache's run (start-up speed)
        from walktune.codegen.background import queue_special, queued

        items = [(v, f, sl, so) for v, f, sl, so in missing if not queued(so)]
        # the friction modes' items (with slip signs) in a job of their own: a compiler of an older walktune
        # sharing the cache refuses such a job whole, and so never drops the others with it
        for group in ([i for i in items if i[2] is None], [i for i in items if i[2] is not None]):
            if group:
                queue_special(self.biped.params, group)

    @classmethod
    def refresh_all(cls) -> list[str]:
        """`refresh` every biped's kernels loaded in this process: call it
        between independent runs (a tuning worker between trials). Returns
        the variants that switched to their optimized library."""
        switched = []
        for ks in cls._loaded.values():
            before = dict(ks.pending)
            ks.refresh()
            switched += [v for v in before if v not in ks.pending]
            for key, (so, drv) in list(ks._special.items()):
                if drv is None and valid(so):
                    entries = np.frombuffer(key[1])  # the flags (20,), then a friction variant's slip signs (2,)
                    ks._special[key] = (so, ks._special_driver(so, key[0], entries[:20],
                                                               entries[20:] if entries.size > 20 else None))
                    switched.append(so.name)
        return switched

    def kernel(self, kind: str, variant: str) -> Kernel:
        return Kernel.of(self.function(kind, variant))

    def function(self, kind: str, variant: str) -> ca.Function:
        so = self._library(variant)
        Kernels._note(so)
        fn: ca.Function = self._functions(variant, so)[kind]
        return fn
