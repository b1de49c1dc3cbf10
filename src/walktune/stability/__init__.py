"""Stability of a periodic gait: return map, fixed point, Floquet multipliers,
gait sensitivity norm, push margins, basin sample.

One concept per module: `coordinates` (reduced coordinates of a section),
`return_map` (the Poincare map P, generic protocol and the biped's),
`fixed_point` (Newton-Raphson, FD Jacobian), `floquet` (multipliers),
`gsn` (Hobbelen & Wisse 2007), `margins` (push margins), `basin`,
`decay` (measured decay in the simulator), `analysis` (all of it for a gait),
`scores` (the study scores), `plots`, `criteria` (when a gait counts as
periodic, stable, recovered); `sensitivity`, the return map's exact
derivatives (the stride's, and a symmetric gait's step map's).
"""
from walktune.stability.analysis import PARTS, StabilityReport, analyze, prepare
from walktune.stability.coordinates import ReducedCoordinates, mirror
from walktune.stability.fixed_point import FixedPoint, find_fixed_point, jacobian
from walktune.stability.floquet import Floquet, floquet
from walktune.stability.return_map import SECTIONS, BipedReturnMap, Crossing, Disturbance, ReturnMap, Section

__all__ = ["PARTS", "SECTIONS", "BipedReturnMap", "Section", "Crossing", "Disturbance", "FixedPoint", "Floquet",
           "ReducedCoordinates", "ReturnMap", "StabilityReport", "analyze", "find_fixed_point", "floquet",
           "jacobian", "mirror", "prepare"]
