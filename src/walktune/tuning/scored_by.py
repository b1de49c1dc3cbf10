"""What scored a trial: the record that lets `export --check` re-simulate it exactly.

A trial's scores depend, in their last digits, on which compiled kernels ran:
on a new machine the generic kernels are first compiled at -O0, then
optimized, and each contact mode's specialized kernels appear one by one
(`walktune.sim.kernels`); the kinds agree to round-off, not bit for bit
(they are different code: other operation orders, constants folded). So a
trial records (user attr ``scored_by``, `record`):

- kernels: the names of the libraries that ran (`Kernels.recording`: each
  name holds its kind, its mode and a hash of walktune's kernel version,
  the compiler, its flags, the CPU, casadi and the driver);
- walktune: the walktune version; sim_options: the simulator's options
  (integrator, tolerances, steps: `SimOptions`' defaults, which scored it).

`export --check` re-simulates with exactly those kernels (`Kernels.pinned`,
compiling any that are missing), so on the machine that ran the study a
correct file reproduces every score bit for bit, and any change of a gain
shows. Where that cannot be (kernels of another machine, compiler or
casadi; another walktune version or simulator options; a trial from before
this record), `notes` says why, and the check compares exactly with this
machine's kernels: a difference is then reported with that reason, never
passed over.
"""
from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from walktune.version import version

__all__ = ["ATTR", "notes", "record", "runnable_here"]

#: The trial user attr holding the record.
ATTR = "scored_by"


def _sim_options() -> dict[str, Any]:
    # imported here: it loads CasADi, which only this needs (start-up speed)
    from walktune.sim.simulator import SimOptions

    return dataclasses.asdict(SimOptions())


def record(kernels) -> dict[str, Any]:
    """The record of an evaluation scored by the library names `kernels`."""
    return {"kernels": sorted(kernels), "walktune": version(), "sim_options": _sim_options()}


def notes(stored: Mapping[str, Any] | None) -> list[str]:
    """Why a re-simulation here may differ from the stored record (empty: it
    should reproduce it bit for bit)."""
    # imported here: it loads CasADi, which only this needs (start-up speed)
    from walktune.codegen.names import foreign

    if not stored:
        return ["the trial does not record which kernels scored it (a study from before walktune recorded "
                "them): generic and specialized kernels agree to round-off only"]
    out = []
    if stored.get("walktune") != version():
        out.append(f"the trial was scored by walktune {stored.get('walktune')}, this is {version()}")
    now = _sim_options()
    changed = sorted(k for k in set(now) | set(stored.get("sim_options", {}))
                     if stored.get("sim_options", {}).get(k) != now.get(k))
    if changed:
        out.append("the simulator's options changed since: " + ", ".join(
            f"{k} {stored.get('sim_options', {}).get(k)!r} -> {now.get(k)!r}" for k in changed))
    bad = foreign(stored.get("kernels", []))
    if bad:
        out.append(f"{len(bad)} of the {len(stored.get('kernels', []))} kernel libraries that scored it were built "
                   "for another machine, compiler or casadi (re-simulated with this machine's)")
    return out


def runnable_here(stored: Mapping[str, Any] | None) -> bool:
    """True if the recorded kernels are ones this machine builds (`Kernels.pinned` can run them)."""
    # imported here: it loads CasADi, which only this needs (start-up speed)
    from walktune.codegen.names import foreign

    return stored is not None and bool(stored) and not foreign(stored.get("kernels", []))
