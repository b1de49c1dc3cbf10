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

from walktune.config import load_yaml
from walktune.config.fields import Fields
from walktune.errors import ConfigError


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
        return load_biped_params(path)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in fields(cls))


# ---- the biped file (configs/biped.yaml), read through walktune.config ----
_SEG_KEYS = ("length", "com", "mass", "gyration")
_TOP = ("L", "M", "g", "segments", "foot_geometry", "name", "description")
_SEGMENTS = ("torso", "thigh", "shank", "foot")
_FOOT = ("a", "b", "h")


def load_biped_params(path: str | Path) -> BipedParams:
    """Read a biped file: L (m), M (kg), g (m/s^2),
    segments.{torso,thigh,shank,foot}.{length,com,mass,gyration} and
    foot_geometry.{a,b,h} (Table I's fractions). Entries left out keep Table
    I's values; every number must be finite and positive."""
    top = Fields(load_yaml(path), str(path))
    top.check_keys(_TOP)
    base = BipedParams()
    kw: dict[str, Any] = {k: top.number(k, min=1e-12) for k in ("L", "M", "g") if k in top}
    segs = top.mapping("segments", default=None)
    if segs is not None:
        segs.check_keys(_SEGMENTS)
    for name in _SEGMENTS:
        old = getattr(base, name)
        seg = segs.mapping(name, default=None) if segs is not None else None
        if seg is None:
            continue
        seg.check_keys(_SEG_KEYS)
        kw[name] = Segment(**{k: seg.number(k, min=1e-12, default=getattr(old, k)) for k in _SEG_KEYS})
    foot = top.mapping("foot_geometry", default=None)
    if foot is not None:
        foot.check_keys(_FOOT)
        for k in _FOOT:
            if k in foot:
                kw[f"foot_{k}"] = foot.number(k, min=1e-12)
    try:
        return BipedParams(**kw)
    except ValueError as exc:
        raise ConfigError(f"{path}: {exc}") from None
