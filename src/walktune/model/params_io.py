"""Load `BipedParams` from YAML (configs/biped.yaml), validated."""
from __future__ import annotations

import math
from pathlib import Path

import yaml

from walktune.errors import ConfigError
from walktune.model.params import BipedParams, Segment

_SEG_KEYS = ("length", "com", "mass", "gyration")
_TOP = ("L", "M", "g", "segments", "foot_geometry", "name", "description")
_SEGMENTS = ("torso", "thigh", "shank", "foot")
_FOOT = ("a", "b", "h")


def _num(file: str, field: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ConfigError(f"{file}: {field} = {v!r}: expected a finite number")
    if v <= 0:
        raise ConfigError(f"{file}: {field} = {v!r}: expected a positive number")
    return float(v)


def _keys(file: str, where: str, d, allowed) -> None:
    if not isinstance(d, dict):
        raise ConfigError(f"{file}: {where or 'top level'}: expected a mapping, got {d!r}")
    for k in d:
        if k not in allowed:
            raise ConfigError(
                f"{file}: {where + '.' if where else ''}{k}: unknown key (allowed: {', '.join(allowed)})"
            )


def load_biped_params(path: str | Path) -> BipedParams:
    """Read a biped file: L, M, g, segments.{torso,thigh,shank,foot}.{length,com,mass,gyration},
    foot_geometry.{a,b,h} (Table I's fractions). Missing entries keep Table I's values."""
    file = str(path)
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise ConfigError(f"{file}: cannot read ({exc.strerror})") from None
    try:
        d = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{file}: malformed YAML ({str(exc).splitlines()[0]})") from None
    d = d or {}
    _keys(file, "", d, _TOP)
    base = BipedParams()
    kw = {}
    for k in ("L", "M", "g"):
        if k in d:
            kw[k] = _num(file, k, d[k])
    segs = d.get("segments", {}) or {}
    _keys(file, "segments", segs, _SEGMENTS)
    for name in _SEGMENTS:
        s = segs.get(name, {}) or {}
        _keys(file, f"segments.{name}", s, _SEG_KEYS)
        old = getattr(base, name)
        vals = {k: _num(file, f"segments.{name}.{k}", s[k]) if k in s else getattr(old, k) for k in _SEG_KEYS}
        kw[name] = Segment(**vals)
    foot = d.get("foot_geometry", {}) or {}
    _keys(file, "foot_geometry", foot, _FOOT)
    for k in _FOOT:
        if k in foot:
            kw[f"foot_{k}"] = _num(file, f"foot_geometry.{k}", foot[k])
    try:
        return BipedParams(**kw)
    except ValueError as exc:
        raise ConfigError(f"{file}: {exc}") from None
