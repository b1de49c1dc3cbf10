"""The `refine:` block of a library file: the settings of the refine stage (`walktune.library.refine`)."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from walktune.config import Fields, load_initial_states
from walktune.errors import ConfigError

__all__ = ["RefineSettings", "parse_refine"]

_KEYS = ("rounds", "max_iter", "trust", "trust_deg", "space", "speed_tol", "initial", "max_time")


@dataclass(frozen=True)
class RefineSettings:
    """The `refine:` block: rounds and max_iter (IPOPT iterations per round)
    of `walktune optimize`; trust: relative half-width of each gain's bounds
    around the entry's value; trust_deg: degrees, for angles; space: 'study'
    (the library's space: entries) or 'all' (`walktune optimize --space
    all`); speed_tol: m/s, the optimiser's band (None: the library's);
    initial: its start state (None: the first scenario's); max_time: s of
    wall time for the whole refinement (start gait, compile, guess, IPOPT,
    verification; None: no limit)."""

    rounds: int = 2
    max_iter: int = 10
    trust: float = 0.2
    trust_deg: float = 3.0
    space: str = "study"
    speed_tol: float | None = None
    initial: str | None = None
    max_time: float | None = None

    def band(self, library_tol: float) -> float:
        """m/s: the optimiser's speed band, speed_tol, else the library's."""
        return library_tol if self.speed_tol is None else self.speed_tol


def parse_refine(value: Any, *, source: str, where: str, speed_tol: float,
                 base: RefineSettings | None = None) -> RefineSettings | None:
    """The validated `refine:` value at `where` of file `source`: false or
    absent (None) -> None (off); true or {} -> `base` or the defaults; a
    mapping of _KEYS -> those over `base` (or the defaults). speed_tol: the
    library's, the largest band allowed. One-line ConfigError naming file,
    field and value otherwise."""
    if value is None or value is False:
        return None
    start = base or RefineSettings()
    if value is True:
        return start
    if not isinstance(value, dict):
        raise ConfigError(f"{source}: {where} = {value!r}: expected false, true or a mapping with "
                          f"{', '.join(_KEYS)}")
    f = Fields(value, source, where)
    f.check_keys(_KEYS)
    out = {}
    for key in ("rounds", "max_iter"):
        if key in f:
            out[key] = f.whole(key)
    if "trust" in f:
        t = f.number("trust", min=0.0)
        if not 0.0 < t < 1.0:
            raise f.error("trust", "expected a fraction in (0, 1), e.g. 0.2 for +-20 %", f.raw("trust"))
        out["trust"] = t
    if "trust_deg" in f:
        d = f.number("trust_deg", min=0.0, max=30.0)
        if d <= 0:
            raise f.error("trust_deg", "expected degrees > 0, e.g. 3", f.raw("trust_deg"))
        out["trust_deg"] = d
    if "space" in f:
        out["space"] = f.string("space", choices=("study", "all"))
    if "speed_tol" in f:
        out["speed_tol"] = f.number("speed_tol", min=0.0, max=speed_tol,
                                    hint=f"within the library's speed_tol {speed_tol:g} m/s")
    if "initial" in f:
        out["initial"] = f.string("initial", choices=list(load_initial_states()))
    if "max_time" in f:
        t = f.number("max_time", min=0.0)
        if t <= 0:
            raise f.error("max_time", "expected seconds > 0", f.raw("max_time"))
        out["max_time"] = t
    return replace(start, **out)
