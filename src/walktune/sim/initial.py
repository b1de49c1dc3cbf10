"""Initial states (the paper's Figs. 4-6) made consistent with the ground.

The paper's states are rounded to two decimals, so they are only nearly
constraint-consistent. The documented rule (model.md): shift the biped along
the ground normal so that the lowest of the points the state names as
touching is on the ground; points within `TOUCH_TOL` of the ground then count
as touching, and the small remaining gaps close by ordinary impacts in the
first instants of the rollout.
"""
from __future__ import annotations

import os
from collections.abc import Iterable
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np
import numpy.typing as npt

from walktune.config.initial_states import default_initial_states_path, load_initial_states
from walktune.errors import ConfigError
from walktune.model.biped import Biped
from walktune.model.symbolic import CONSTRAINTS, POINTS

if TYPE_CHECKING:  # (only their types: the run path does not import the config loader)
    from walktune.config.initial_states import InitialStateSpec
    from walktune.ground.terrain import Terrain

TOUCH_TOL = 0.02  # m: a named contact point this close above the ground is "touching"


def project_to_contacts(biped: Biped, q: npt.ArrayLike, names: Iterable[str], slope: float = 0.0, iters: int = 20) -> np.ndarray:
    """The nearest q (Gauss-Newton, minimum-norm steps) with the named
    constraints' gaps exactly zero. q (9,); names among CONSTRAINTS. Used by
    tests to build exactly consistent configurations."""
    idx = [CONSTRAINTS.index(n) for n in names]
    e = biped.expr
    f = ca.Function("gj", [e.q, e.slope], [e.gaps, ca.jacobian(e.gaps, e.q)])
    q = np.array(q, float)
    for _ in range(iters):
        g, J = f(q, slope)
        g = np.array(g).ravel()[idx]
        J = np.array(J)[idx]
        if np.abs(g).max(initial=0) < 1e-13:
            break
        q = q - np.linalg.pinv(J) @ g
    return q


def settle_on_ground(biped: Biped, q: npt.ArrayLike, touching: Iterable[str], slope: float = 0.0, *,
                     terrain: Terrain | None = None) -> np.ndarray:
    """Shift q along the ground normal so that the lowest touching point is on
    the ground (the rule of this module's docstring). q (9,) -> (9,).
    terrain: a `walktune.ground.Terrain` with a height profile d (measured
    from the line of `slope`): q is then shifted along the line's normal so
    that the lowest touching point is on the profile (exactly: the shift
    leaves every point's position along the line alone)."""
    q = np.array(q, float)
    n = np.array([-np.sin(slope), np.cos(slope)])
    if terrain is not None and terrain.profiled:
        P = biped.points(q)
        t = np.array([np.cos(slope), np.sin(slope)])
        names = [k for k in touching if k in POINTS] or list(POINTS)
        q[0:2] -= min(n @ P[k] - float(terrain.height(t @ P[k])) for k in names) * n
        return q
    gaps = biped.gaps(q, slope)
    names = [k for k in touching if k in POINTS] or list(POINTS)
    lowest = min(gaps[POINTS.index(k)] for k in names)
    q[0:2] -= lowest * n
    return q


_CACHE: dict[tuple[str, int, int], dict[str, InitialStateSpec]] = {}


def _states(path: str | os.PathLike[str] | None) -> dict[str, InitialStateSpec]:
    """The initial states of a file (`load_initial_states`), read once per
    file version (its path, size and modification time)."""
    file = os.fspath(default_initial_states_path() if path is None else path)
    try:
        st = os.stat(file)
        key = (os.path.abspath(file), st.st_mtime_ns, st.st_size)
    except OSError:  # let the loader report the missing file
        return load_initial_states(path)
    if key not in _CACHE:
        _CACHE[key] = load_initial_states(path)
    return _CACHE[key]


def initial_state(name: str, biped: Biped | None = None, slope: float = 0.0,
                  path: str | os.PathLike[str] | None = None) -> np.ndarray:
    """q (9,) of a named initial state (configs/initial_states.yaml: fig4,
    fig5, fig6, the paper's, all at rest), made consistent with the ground by
    `settle_on_ground` with the contact points the state names.

    Unknown names raise ConfigError listing the known ones.
    """
    states = _states(path)
    if name not in states:
        raise ConfigError(f"initial state {name!r}: unknown (known: {', '.join(sorted(states))})")
    spec = states[name]
    if biped is None:
        biped = Biped.default()
    return settle_on_ground(biped, np.asarray(spec.q, float), spec.contact, slope)
