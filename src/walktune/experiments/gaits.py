"""The paper's gaits (Section IV-B 1-3): gain file, initial state, its numbers.

Each `GaitSpec` names a gain file of configs/gains, optional flat-name
overrides (`Gains.with_values`, angles in degrees), an initial state of
configs/initial_states.yaml and what the paper reports for it.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from walktune.config import gains_path, load_initial_states
from walktune.controller.gains import Gains

__all__ = ["GaitSpec", "SPEED_GAITS", "TABLE3_GAIT", "FIG4_STARTS", "GAITS", "load_gains", "initial_q", "initial_contact",
           "relative_error"]


@dataclass(frozen=True)
class GaitSpec:
    """One of the paper's gaits.

    key: short name ('slow', 'normal', 'fast', 'table3'); figure: the
    paper's figure ('Fig. 6'); gains: a file stem of configs/gains;
    overrides: flat gain names -> values (degrees for angles); initial: a
    name of configs/initial_states.yaml; paper: the paper's numbers
    (speed m/s, cot (c_mt), double_support fraction), absent when not given.
    gain_set: a `walktune.Gains` used instead of the file (command-line
    gains); initial_state: a `walktune.config.InitialStateSpec` used instead
    of the named state (command-line initial states, possibly with qdot);
    robot: a `walktune.robot.RobotProfile` the gait runs on (None: the paper's world);
    friction: the feet's Coulomb coefficient mu, 1 (None: the robot's friction_mu, else inf: no slip).
    """

    key: str
    figure: str
    gains: str
    initial: str
    paper: Mapping[str, float] = field(default_factory=dict)
    overrides: Mapping[str, float] = field(default_factory=dict)
    label: str = ""
    gain_set: Any = None
    initial_state: Any = None
    robot: Any = None
    friction: float | None = None

    def ground_friction(self) -> float:
        """The friction coefficient the gait's rollouts use: `friction`, else the robot's friction_mu, else inf."""
        if self.friction is not None:
            return self.friction
        return self.robot.friction_mu if self.robot is not None else math.inf

    def title(self) -> str:
        return self.label or f"{self.gains} from {self.initial}"


#: Table II with k_d2 (state 1) = 600, 700, 800 (Figs. 6, 4, 5).
SPEED_GAITS = (
    GaitSpec("slow", "Fig. 6", "table2_slow", "fig6",
             {"speed": 0.68, "cot": 0.17, "double_support": 0.183}, label="Table II, k_d2 = 600, from fig6"),
    GaitSpec("normal", "Fig. 4", "table2", "fig4",
             {"speed": 0.81, "cot": 0.19, "double_support": 0.156}, label="Table II, k_d2 = 700, from fig4"),
    GaitSpec("fast", "Fig. 5", "table2_fast", "fig5",
             {"speed": 0.92, "cot": 0.22, "double_support": 0.16}, label="Table II, k_d2 = 800, from fig5"),
)
#: Table III from fig4 (Fig. 10).
TABLE3_GAIT = GaitSpec("table3", "Fig. 10", "table3", "fig4", {"speed": 0.97}, label="Table III from fig4")
#: The slow and fast gains started from fig4 instead: cross-checks of the
#: pushes when a gait's own start does not walk (not the paper's runs).
FIG4_STARTS = (
    GaitSpec("slow_fig4", "", "table2_slow", "fig4", {"speed": 0.68}, label="Table II, k_d2 = 600, from fig4"),
    GaitSpec("fast_fig4", "", "table2_fast", "fig4", {"speed": 0.92}, label="Table II, k_d2 = 800, from fig4"),
)
GAITS = {g.key: g for g in SPEED_GAITS + (TABLE3_GAIT,) + FIG4_STARTS}


def load_gains(spec: GaitSpec):
    """The `walktune.Gains` of a gait (its file, or its gain_set, with the overrides applied)."""
    if spec.gain_set is not None:
        gains = spec.gain_set
    else:
        gains = Gains.from_yaml(gains_path(spec.gains))
    return gains.with_values(dict(spec.overrides)) if spec.overrides else gains


def initial_contact(name: str) -> tuple[str, ...]:
    """The contact points a named initial state lists (configs/initial_states.yaml)."""
    return load_initial_states()[name].contact


def initial_q(name: str) -> np.ndarray:
    """q (9,) of a named initial state as written (the simulator settles it
    on the ground by the contact points `initial_contact` lists)."""
    return np.asarray(load_initial_states()[name].q, float)


def relative_error(ours: float, paper: float) -> float:
    """(ours - paper) / paper; NaN when either is missing."""
    if ours is None or paper is None or not (math.isfinite(ours) and math.isfinite(paper)) or paper == 0:
        return math.nan
    return (ours - paper) / paper
