"""The background compiler of mode-specialized kernels (`python -m walktune.sim.specialize CACHE`).

A rollout asks for the kernels of each contact mode it visits, specialized
to that mode (the flags act, slide, mon, fwd as constants: the masked rows
of eq. (3) drop out; about 2.6x fewer operations per flow evaluation). The
requests are job files in the kernel cache (`special-*.job`: a pickle of
the biped's parameters and (variant, flags, library path) items). One
detached, niced compiler per cache (a file lock, `special.lock`) takes the
jobs one after another until none is left, and compiles each missing
library (`walktune.sim.kernels.compile_special`); a process picks them up at
its next start or `Kernels.refresh_all` (between tuning trials), never
within a rollout.
"""
from __future__ import annotations

import fcntl
import pickle
import sys
from pathlib import Path

__all__ = ["main"]


def _run_jobs(cache: Path) -> None:
    from walktune.model.biped import Biped
    from walktune.sim.kernels import compile_special

    bipeds: dict = {}
    while True:
        jobs = sorted(cache.glob("special-*.job"), key=lambda p: p.stat().st_mtime)
        if not jobs:
            return
        for job in jobs:
            try:
                with open(job, "rb") as fh:
                    spec = pickle.load(fh)
            except (OSError, pickle.PickleError, EOFError):
                job.unlink(missing_ok=True)
                continue
            key = repr(spec["params"])
            biped = bipeds.get(key) or bipeds.setdefault(key, Biped(spec["params"]))
            for variant, flags, so in spec["items"]:
                try:
                    compile_special(biped, variant, flags, Path(so))
                except Exception as exc:  # noqa: BLE001 - a failed one is simply not there; the generic kernels serve
                    print(f"walktune: specialized kernels {so}: {exc}", file=sys.stderr)
                finally:
                    Path(so + ".queued").unlink(missing_ok=True)
            job.unlink(missing_ok=True)


def main(argv: list[str] | None = None) -> int:
    cache = Path((argv if argv is not None else sys.argv[1:])[0])
    while True:
        with open(cache / "special.lock", "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return 0  # another compiler runs and takes the jobs
            _run_jobs(cache)
        # a job queued while the lock was about to be released: take it too
        if not any(cache.glob("special-*.job")):
            return 0


if __name__ == "__main__":
    sys.exit(main())
