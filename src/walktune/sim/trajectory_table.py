"""The recorded trajectory of a rollout as a table of named columns with units.

`trajectory_columns(result)` gives the columns, `write_csv(result, path)`
writes them as CSV with one header row of "name [unit]" (read it back with
`read_csv`, or any CSV reader). The columns, in order:

- t [s]: the sample times (an event appears twice: before and after its reset);
- x, y [m], th, th1 ... th6 [rad]: q in model.md's order (absolute angles);
- dx, dy [m/s], dth ... dth6 [rad/s]: qdot;
- u_hip_r, u_knee_r, u_ankle_r, u_hip_l, u_knee_l, u_ankle_l [N m]: the joint
  torques of eq. (15) (in `ideal` mode the ones it would apply);
- fn_toe_r, fn_heel_r, fn_toe_l, fn_heel_l [N]: the ground's normal force on
  each contact point (eq. (7)'s multipliers, pushing away from the ground);
  ft_... [N]: their no-slip forces along the ground (positive forward);
  knee_r, knee_l [N m]: the knee locks' torques; 0 where not held
  (absent when the result has no forces: a test double);
- active [bits]: the held constraints (bit 0 toe_r, 1 heel_r, 2 toe_l, 3
  heel_l, 4 knee_r, 5 knee_l); leg_state_r, leg_state_l [1]: leg states 1-4.

Numbers are written with 17 significant digits: read back, they are the
recorded floats exactly.
"""
from __future__ import annotations

import csv
import os
from pathlib import Path

import numpy as np

from walktune.config import atomic_write
from walktune.model.symbolic import Q_NAMES, QD_NAMES
from walktune.sim.result import RolloutResult

__all__ = ["COLUMN_UNITS", "trajectory_columns", "write_csv", "read_csv"]

_JOINTS = ("hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l")
_POINTS = ("toe_r", "heel_r", "toe_l", "heel_l")


def _unit_of_q(name: str) -> str:
    return "m" if name in ("x", "y") else "rad"


#: Every column's unit, by name.
COLUMN_UNITS: dict[str, str] = {
    "t": "s",
    **{n: _unit_of_q(n) for n in Q_NAMES},
    **{d: _unit_of_q(n) + "/s" for n, d in zip(Q_NAMES, QD_NAMES)},
    **{f"u_{j}": "N m" for j in _JOINTS},
    **{f"fn_{p}": "N" for p in _POINTS},
    **{f"ft_{p}": "N" for p in _POINTS},
    "knee_r": "N m", "knee_l": "N m",
    "active": "bits", "leg_state_r": "1", "leg_state_l": "1",
}


def trajectory_columns(result: RolloutResult) -> dict[str, np.ndarray]:
    """{name: (N,) column} of a RolloutResult, in the module docstring's order."""
    cols: dict[str, np.ndarray] = {"t": np.asarray(result.t, float)}
    q, qd, u = np.asarray(result.q, float), np.asarray(result.qdot, float), np.asarray(result.u, float)
    cols.update({n: q[:, i] for i, n in enumerate(Q_NAMES)})
    cols.update({n: qd[:, i] for i, n in enumerate(QD_NAMES)})
    cols.update({f"u_{j}": u[:, i] for i, j in enumerate(_JOINTS)})
    if result.forces is not None:
        f = np.asarray(result.forces, float)   # ROWS order: n_*, t_*, knee_r, knee_l
        cols.update({f"fn_{p}": f[:, i] for i, p in enumerate(_POINTS)})
        cols.update({f"ft_{p}": f[:, 4 + i] for i, p in enumerate(_POINTS)})
        cols.update({"knee_r": f[:, 8], "knee_l": f[:, 9]})
    cols["active"] = np.asarray(result.active, np.int64)
    legs = np.asarray(result.leg_states, np.int64)
    cols["leg_state_r"], cols["leg_state_l"] = legs[:, 0], legs[:, 1]
    return cols


def _text(x: float) -> str:
    return str(int(x)) if isinstance(x, (int, np.integer)) else format(float(x), ".17g")


def write_csv(result: RolloutResult, path: str | os.PathLike[str]) -> Path:
    """Write the trajectory of `result` to `path` as CSV (atomically); returns the path."""
    cols = trajectory_columns(result)
    names = list(cols)
    rows = zip(*(cols[n].tolist() for n in names))
    with atomic_write(path, "w") as handle:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow([f"{n} [{COLUMN_UNITS[n]}]" for n in names])
        writer.writerows([_text(v) for v in row] for row in rows)
    return Path(path)


def read_csv(path: str | os.PathLike[str]) -> tuple[dict[str, str], dict[str, np.ndarray]]:
    """({name: unit}, {name: (N,) column}) of a file written by `write_csv`."""
    with open(path, newline="") as handle:
        reader = csv.reader(handle)
        header = next(reader)
        data = np.array([[float(v) for v in row] for row in reader], dtype=float).reshape(-1, len(header))
    units, cols = {}, {}
    for i, head in enumerate(header):
        name, _, unit = head.partition(" [")
        units[name] = unit.rstrip("]")
        cols[name] = data[:, i]
    return units, cols
