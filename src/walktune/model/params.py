"""Geometric and inertial parameters of the seven-link biped (Table I).

All lengths in m, masses in kg, g in m/s^2. The segment table follows Table I
of the paper with the conventions of `docs/model.md`: each segment's
centre of mass lies along its axis at `com` * length from its proximal joint
(torso: from the hip; thigh: from the hip; shank: from the knee); the foot's
centre of mass lies on the sole, `com` * l4 from the heel (directly below the
ankle); I = m (r l)^2 about the centre of mass (the caption of Fig. 1).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Segment:
    """One row of Table I, as fractions.

    length: l/L; com: l_c/l; mass: m/M; gyration: r/l (all dimensionless).
    """

    length: float
    com: float
    mass: float
    gyration: float


@dataclass(frozen=True)
class BipedParams:
    """Table I with body height L (m), mass M (kg) and gravity g (m/s^2).

    foot_a, foot_b: toe ahead of / heel behind the ankle along the sole, as
    fractions of l4; foot_h: ankle height above the sole, as a fraction of L.
    """

    L: float = 1.8
    M: float = 75.0
    g: float = 9.81
    torso: Segment = Segment(0.288, 0.626, 0.6780, 0.496)
    thigh: Segment = Segment(0.245, 0.433, 0.1000, 0.323)
    shank: Segment = Segment(0.246, 0.433, 0.0465, 0.302)
    foot: Segment = Segment(0.152, 0.250, 0.0145, 0.475)
    foot_a: float = 0.75
    foot_b: float = 0.25
    foot_h: float = 0.039

    def __post_init__(self) -> None:
        for name in ("L", "M", "g"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"BipedParams.{name} = {v!r}: expected a positive number")
        total = self.torso.mass + 2 * (self.thigh.mass + self.shank.mass + self.foot.mass)
        if abs(total - 1.0) > 1e-6:
            raise ValueError(f"BipedParams: segment mass fractions sum to {total:.6f}, not 1")

    # Derived quantities (SI) -------------------------------------------------
    def length(self, seg: Segment) -> float:
        return seg.length * self.L

    def mass(self, seg: Segment) -> float:
        return seg.mass * self.M

    def inertia(self, seg: Segment) -> float:
        """Moment of inertia about the centre of mass, kg m^2 (I = m r^2)."""
        return self.mass(seg) * (seg.gyration * self.length(seg)) ** 2

    @property
    def a(self) -> float:
        """Toe ahead of the ankle along the sole, m."""
        return self.foot_a * self.length(self.foot)

    @property
    def b(self) -> float:
        """Heel behind the ankle along the sole, m."""
        return self.foot_b * self.length(self.foot)

    @property
    def h(self) -> float:
        """Ankle height above the sole, m."""
        return self.foot_h * self.L

    def with_values(self, **kw: Any) -> BipedParams:
        return replace(self, **kw)

    @classmethod
    def from_yaml(cls, path: str | Path) -> BipedParams:
        from walktune.model.params_io import load_biped_params

        return load_biped_params(path)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))
