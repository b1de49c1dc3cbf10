"""The gain file's schema as data (configs/gains/*.yaml; the layout: `walktune.controller.gains_io`).

Three mappings: the top level, a leg's table (`right:` / `left:`) and a row
of a `states:` table (one leg state of Fig. 3, the columns of Tables II and
III). Gains in N m/rad and N m s/rad, never negative; angles in degrees,
within +-ANGLE_LIMIT_DEG (a value outside its physically meaningful range,
`leg_gains.ANGLE_RANGE_DEG`, loads with a warning). The reader
(`walktune.controller.gains_io`) checks every mapping's keys and reads every
value through these rows; the rows 1-4 of a table and the torso gains that
repeat in every row are its own checks. The tables of docs/file-formats.md
are made from them.
"""
from __future__ import annotations

from walktune.config.fields import NONNEGATIVE_HINT
from walktune.config.schema import REQUIRED, Field, Kind, Schema
from walktune.controller.leg_gains import ANGLE_LIMIT_DEG

__all__ = ["ANGLE_HINT", "GAIN_FILE", "LEG_TABLE", "STATE_ROW", "gain_row", "angle_row"]

#: The hint of an angle beyond ANGLE_LIMIT_DEG.
ANGLE_HINT = "angles are in degrees"


def gain_row(key: str, unit: str, doc: str) -> Field:
    """A stiffness or damping: >= 0, required."""
    return Field(key, Kind.NUMBER, unit=unit, lo=0.0, hint=NONNEGATIVE_HINT, default=REQUIRED, doc=doc)


def angle_row(key: str, doc: str, *, nullable: bool = False) -> Field:
    """An angle in degrees within +-ANGLE_LIMIT_DEG, required."""
    return Field(key, Kind.NUMBER, unit="deg", lo=-ANGLE_LIMIT_DEG, hi=ANGLE_LIMIT_DEG, hint=ANGLE_HINT,
                 nullable=nullable, default=REQUIRED, doc=doc)


#: The top level of a gain file.
GAIN_FILE = Schema("gain file", (
    Field("name", Kind.TEXT, default="", doc="the gain set's name"),
    Field("description", Kind.TEXT, default="", doc="free text"),
    angle_row("th_b", "torso attraction angle, from +x"),
    Field("states", Kind.MAPPING, doc="the rows 1-4 (leg states of Fig. 3) for both legs; or right: and left:"),
    Field("right", Kind.MAPPING, doc="{states: ...}: the right leg's own table (then left: too)"),
    Field("left", Kind.MAPPING, doc="{states: ...}: the left leg's own table (then right: too)"),
    Field("provenance", Kind.MAPPING, doc="where a tuned set came from (kept apart from the gains)"),
))

#: `right:` / `left:`.
LEG_TABLE = Schema("leg table", (
    Field("states", Kind.MAPPING, default=REQUIRED, doc="the rows 1-4 of this leg"),
))

#: One row of a `states:` table (Tables II/III); k_d1 and b_d1 (the torso) equal in every row.
STATE_ROW = Schema("leg-state row", (
    gain_row("k_d1", "N m/rad", "torso stiffness (the same in every row)"),
    gain_row("k_d2", "N m/rad", "hip (thigh) stiffness"),
    gain_row("k_d3", "N m/rad", "knee stiffness"),
    gain_row("k_d4", "N m/rad", "ankle stiffness"),
    gain_row("b_d1", "N m s/rad", "torso damping (the same in every row)"),
    gain_row("b_d2", "N m s/rad", "hip (thigh) damping"),
    gain_row("b_d3", "N m s/rad", "knee damping"),
    gain_row("b_d4", "N m s/rad", "ankle damping"),
    angle_row("th_l", "thigh attraction angle, from +x; null (Table II's '-') where k_d2 and b_d2 are 0",
              nullable=True),
    angle_row("th_a", "ankle attraction angle, relative"),
))
