"""A scenario of a study: one rollout a gain set is scored on (`walktune.tuning.evaluate`)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from walktune.ground import parse_terrain
from walktune.plant.variant import Actuation
from walktune.sim.result import Push

__all__ = ["Scenario"]


@dataclass(frozen=True)
class Scenario:
    """One rollout a gain set is scored on.

    initial: name of an initial state (configs/initial_states.yaml: fig4,
    fig5, fig6); duration: s; slope_deg: ground slope, DEGREES (positive
    uphill along +x; `simulate` takes radians); pushes: tuple of `walktune.sim.result.Push` (N, s);
    actuation: 'joints' or 'ideal', or None to use the caller's mode;
    name: a label (default: built from the other fields, e.g.
    'fig4+200N@4s'); terrain: a terrain spec (`walktune.ground.parse_terrain`:
    'steps:0.01@1.5', 'rough:sigma=0.01,corr=0.3,seed=1', ...) or '' (the
    line of slope_deg); a terrain other than flat needs slope_deg 0; robot:
    a `walktune.robot.RobotProfile` the rollout runs on, or None (the
    paper's world); family: a `walktune.tuning.family.Family` (episodes on
    randomised draws, on the family's own terrain, scored by fall_rate and
    steps_walked) or None; friction: the feet's Coulomb coefficient mu, 1
    (> 0; math.inf: no slip; None: not given, the robot profile's
    friction_mu, else no slip).
    """

    initial: str
    duration: float = 10.0
    slope_deg: float = 0.0
    pushes: tuple[Push, ...] = ()
    actuation: str | None = None
    name: str = field(default="", compare=False)
    terrain: str = ""
    robot: Any = None
    family: Any = None
    friction: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "duration", float(self.duration))
        object.__setattr__(self, "slope_deg", float(self.slope_deg))
        object.__setattr__(self, "pushes", tuple(self.pushes))
        if not self.duration > 0:
            raise ValueError(f"Scenario: duration must be > 0 s, got {self.duration!r}")
        if self.actuation is not None and self.actuation not in tuple(Actuation):
            raise ValueError(f"Scenario: actuation must be one of {tuple(a.value for a in Actuation)}, got {self.actuation!r}")
        if self.terrain:
            spec = parse_terrain(self.terrain).spec  # a bad spec: one-line ValueError
            object.__setattr__(self, "terrain", "" if spec == "flat" else spec)
            if self.terrain and self.slope_deg:
                raise ValueError(f"Scenario: slope {self.slope_deg:g} with terrain {self.terrain!r}: give the slope"
                                 " as the terrain slope:DEG")
        if self.friction is not None:
            mu = self.friction
            if isinstance(mu, bool) or not isinstance(mu, (int, float)) or not mu > 0:
                raise ValueError(f"Scenario: friction must be > 0 (math.inf: no slip), got {mu!r}")
            object.__setattr__(self, "friction", float(mu))
        if not self.name:
            object.__setattr__(self, "name", self.default_name())

    def default_name(self) -> str:
        """'fig4', 'fig4/slope+5deg', 'fig4+200N@4s', ... from the fields."""
        label = self.initial
        if self.slope_deg:
            label += f"/slope{self.slope_deg:+g}deg"
        if self.terrain:
            label += f"/{self.terrain}"
        for p in self.pushes:
            label += f"{p.fx:+g}N@{p.t_start:g}s"
        if self.robot is not None:
            label += f"/{self.robot.name}"
        if self.friction is not None and math.isfinite(self.friction):
            label += f"/mu{self.friction:g}"
        if self.family is not None:
            label += f"/family{self.family.episodes}x{self.family.max_steps}"
        return label

    def ground(self) -> Any:
        """The `walktune.ground.Terrain` of the scenario, or None (the line of slope_deg)."""
        if not self.terrain:
            return None
        return parse_terrain(self.terrain)

    def to_dict(self) -> dict[str, Any]:
        """Plain data in the study file's layout (for provenance and storage;
        the key `slope` is in degrees, as in the study files)."""
        out: dict[str, Any] = {"name": self.name, "initial": self.initial, "duration": self.duration}
        if self.slope_deg:
            out["slope"] = self.slope_deg
        if self.pushes:
            out["pushes"] = [{"at": p.t_start, "duration": p.duration, "force": p.fx} for p in self.pushes]
        if self.actuation is not None:
            out["actuation"] = self.actuation
        if self.terrain:
            out["terrain"] = self.terrain
        if self.robot is not None:
            out["robot"] = self.robot.name
        if self.family is not None:
            out["family"] = self.family.to_dict()
        if self.friction is not None:  # only then: the identity of studies without one is unchanged
            out["friction"] = self.friction if math.isfinite(self.friction) else "inf"
        return out

    @property
    def has_push(self) -> bool:
        return bool(self.pushes)
