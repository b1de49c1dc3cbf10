"""Load `BipedParams` from YAML (configs/biped.yaml) through walktune.config."""
from __future__ import annotations

from pathlib import Path
from typing import Any

from walktune.config import load_yaml
from walktune.config.fields import Fields
from walktune.errors import ConfigError
from walktune.model.params import BipedParams, Segment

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
