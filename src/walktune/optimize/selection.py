"""Which gains the optimiser varies, and their bounds.

Either a study-style `space:` (the `space:` of a studies/*.yaml file, or a
file holding only that mapping; `walktune.tuning.space`) or `all`: every
entry of the gain table (both legs tied, `Gains.names()`) with bounds 0.25
to 4 times its Table II value, and angles within +-15 degrees of it. Entries
that are 0 in Table II stay fixed (no scale to bound them by; state 3's knee
spring k_d3@3 and state 4's hip terms). Where the start gain set lies
outside these bounds, the bound is widened to the start value.

The --space file's schema is SPACE_FILE: a study file's top level
(`walktune.tuning.study_schema.STUDY`) in which only `space:` is required;
its entries are `walktune.tuning.space`'s GAIN_ENTRY and ANGLE_ENTRY.

Flat names and units as in `Gains.get`: N m/rad, N m s/rad, DEGREES.
Inside the optimiser each gain is a scaled variable z = value / scale
(scale = |start|, in SI and radians; angles: scale 1, in radians).
"""
from __future__ import annotations

import os
from dataclasses import dataclass, replace

import numpy as np

from walktune.config import Fields, load_yaml
from walktune.config.schema import Schema
from walktune.controller.gain_layout import LEG_KEYS
from walktune.controller.gain_names import is_angle
from walktune.controller.gains import Gains
from walktune.errors import ConfigError
from walktune.tuning.space import load_space
from walktune.tuning.study_schema import STUDY

__all__ = ["SPACE_FILE", "GainSelection", "load_selection", "select_all", "select_space"]

#: The top level of a `walktune optimize --space FILE` file: a study file, or a file with only `space:`.
SPACE_FILE = Schema("optimize --space file", tuple(
    f if f.key == "space" else replace(f, default=None if f.required else f.default) for f in STUDY.fields))

ALL_FACTOR = (0.25, 4.0)
ALL_ANGLE_DEG = 15.0


def table_indices(name: str) -> tuple[int, ...]:
    """Indices of a flat name in the (67,) gain table of the kernels:
    [k_d1, b_d1, th_b, right leg 4 states x 8 LEG_KEYS, left leg likewise]."""
    if name in ("k_d1", "b_d1", "th_b"):
        return (("k_d1", "b_d1", "th_b").index(name),)
    side, _, rest = name.rpartition(".")
    key, s = rest.split("@")
    legs = {"": (0, 1), "right": (0,), "left": (1,)}[side]
    return tuple(3 + 32 * leg + 8 * (int(s) - 1) + LEG_KEYS.index(key) for leg in legs)


@dataclass(frozen=True)
class GainSelection:
    """names (n,); start, low, high (n,) in flat units (degrees for angles);
    how: 'all' or the space file it came from."""

    names: tuple
    start: np.ndarray
    low: np.ndarray
    high: np.ndarray
    how: str

    @property
    def angle(self) -> np.ndarray:
        return np.array([is_angle(n) for n in self.names], bool)

    def _si(self, v):
        v = np.asarray(v, float)
        return np.where(self.angle, np.radians(v), v)

    @property
    def scale(self) -> np.ndarray:
        """Variable scale (n,): |start| in SI for gains (at least 1e-3), 1 for angles (rad)."""
        return np.where(self.angle, 1.0, np.maximum(np.abs(self._si(self.start)), 1e-3))

    def to_z(self, values) -> np.ndarray:
        return self._si(values) / self.scale

    def from_z(self, z) -> np.ndarray:
        si = np.asarray(z, float) * self.scale
        return np.where(self.angle, np.degrees(si), si)

    def z_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.to_z(self.low), self.to_z(self.high)

    def projection(self) -> np.ndarray:
        """P (67, n): table = fixed + P (scale * z)."""
        P = np.zeros((67, len(self.names)))
        for j, n in enumerate(self.names):
            for i in table_indices(n):
                P[i, j] = 1.0
        return P

    def gains(self, base: Gains, values) -> Gains:
        """base with the selected entries set to `values` (flat units)."""
        return base.with_values({n: float(v) for n, v in zip(self.names, values)}, source="optimize")

    def describe(self) -> str:
        return (f"{len(self.names)} gains ({self.how}): "
                + ", ".join(f"{n} [{lo:.4g}, {hi:.4g}]" for n, lo, hi in zip(self.names, self.low, self.high)))


def select_all(*, start: Gains, reference: Gains) -> GainSelection:
    """Every entry of the tied gain table that is nonzero in `reference`
    (Table II): gains in [0.25, 4] x reference, angles reference +-15 deg,
    each widened to contain the start value. Per-leg start sets that differ
    between the legs cannot be tied: ConfigError."""
    names, st, lo, hi = [], [], [], []
    for n in reference.names():
        ref = reference.get(n)
        if ref == 0.0 and not is_angle(n):
            continue
        try:
            s = start.get(n)
        except ConfigError as exc:
            raise ConfigError(f"--space all: {exc}") from None
        if is_angle(n):
            a, b = ref - ALL_ANGLE_DEG, ref + ALL_ANGLE_DEG
        else:
            a, b = ALL_FACTOR[0] * ref, ALL_FACTOR[1] * ref
        names.append(n)
        st.append(s)
        lo.append(min(a, s))
        hi.append(max(b, s))
    return GainSelection(tuple(names), np.array(st), np.array(lo), np.array(hi), "all")


def select_space(*, start: Gains, fields: Fields, how: str) -> GainSelection:
    """The entries of a study `space:` mapping; the start value is clipped
    into [low, high]."""
    space = load_space(fields, start)
    names = space.names
    lo = np.array([p.low for p in space.parameters])
    hi = np.array([p.high for p in space.parameters])
    st = np.clip(np.array([start.get(n) for n in names]), lo, hi)
    return GainSelection(tuple(names), st, lo, hi, how)


def load_selection(*, spec: str, start: Gains, reference: Gains) -> GainSelection:
    """`all` or a YAML file with a `space:` mapping (a study file, or a file
    with only `space:`). Unknown gain names and top-level keys that a study
    file does not have: ConfigError naming file and field."""
    if spec == "all":
        return select_all(start=start, reference=reference)
    if not os.path.exists(spec):
        raise ConfigError(f"--space {spec}: no such file (give a YAML file with a space: mapping, or 'all')")
    data = load_yaml(spec)
    top = Fields(data, os.fspath(spec))

    if "space" not in top and set(top) <= set(SPACE_FILE.keys):
        raise ConfigError(f"{spec}: space: missing (a mapping of gain names to {{low, high}})")
    # a typo ("spaec:"), a stray key or a bad value of a study field is an error, not silently ignored
    return select_space(start=start, fields=SPACE_FILE.read(top)["space"], how=os.fspath(spec))

