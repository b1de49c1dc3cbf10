"""The `refine:` block of a library file: the settings of the refine stage (`walktune.library.refine`)."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

from walktune.config import Fields, load_initial_states
from walktune.errors import ConfigError
from walktune.library.schema import REFINE

__all__ = ["RefineSettings", "parse_refine"]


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

    rounds: int = REFINE.default("rounds")
    max_iter: int = REFINE.default("max_iter")
    trust: float = REFINE.default("trust")
    trust_deg: float = REFINE.default("trust_deg")
    space: str = REFINE.default("space")
    speed_tol: float | None = REFINE.default("speed_tol")
    initial: str | None = REFINE.default("initial")
    max_time: float | None = REFINE.default("max_time")

    def band(self, library_tol: float) -> float:
        """m/s: the optimiser's speed band, speed_tol, else the library's."""
        return library_tol if self.speed_tol is None else self.speed_tol


def parse_refine(value: Any, *, source: str, where: str, speed_tol: float,
                 base: RefineSettings | None = None) -> RefineSettings | None:
    """The validated `refine:` value at `where` of file `source`: false or
    absent (None) -> None (off); true or {} -> `base` or the defaults; a
    mapping of REFINE's keys -> those over `base` (or the defaults). speed_tol: the
    library's, the largest band allowed. One-line ConfigError naming file,
    field and value otherwise."""
    if value is None or value is False:
        return None
    start = base or RefineSettings()
    if value is True:
        return start
    if not isinstance(value, dict):
        raise ConfigError(f"{source}: {where} = {value!r}: expected false, true or a mapping with "
                          f"{', '.join(REFINE.keys)}")
    f = Fields(value, source, where)
    REFINE.check(f)
    override: dict[str, dict[str, Any]] = {
        "speed_tol": {"hi": speed_tol, "hint": f"within the library's speed_tol {speed_tol:g} m/s"},
        "initial": {"choices": tuple(load_initial_states())}}
    return replace(start, **{key: REFINE.get(f, key, **override.get(key, {})) for key in REFINE.keys if key in f})
