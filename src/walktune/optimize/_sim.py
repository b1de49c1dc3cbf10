"""What `walktune.optimize` builds its NLP from: the same plant as the simulator's.

The symbolic flow of one contact mode is the simulator's (`walktune.plant.flow.Plant`:
eq. (7) with masked rows, Q_d of eq. (16), the torques of eq. (15), the
guards and aux outputs); the mode's flags are `walktune.plant.mode.Mode.flags`;
the parameter vector p is assembled by name from `walktune.plant.layout.P`;
the consistent mode at a state is the simulator's choice
(`walktune.sim.select.select_mode`); the compiler and the cache are
`walktune.codegen`'s. No private name of another package is used.
"""
from __future__ import annotations

from typing import Any

import casadi as ca

from walktune.codegen.cache import cache_dir
from walktune.codegen.toolchain import check_compiler
from walktune.plant.flow import Plant
from walktune.plant.gains import gain_table
from walktune.plant.guards import BIG
from walktune.plant.layout import AUX as _AUX
from walktune.plant.layout import GUARDS, NX, P
from walktune.plant.mode import Mode
from walktune.plant.variant import Actuation, PlantVariant, Sliding
from walktune.sim.simulator import SimOptions

__all__ = ["AUX", "BIG", "NG", "NX", "N_GAINS", "FlowFactory", "SimOptions", "cache_dir", "check_compiler",
           "gain_table", "plant_variant"]

#: aux slices by name
AUX = {e.name: _AUX.slice(e.name) for e in _AUX.entries}
NG = GUARDS.size
N_GAINS = P.entry("gains").size


def plant_variant(mode: Mode, actuation: str) -> PlantVariant:
    """The plant variant the optimiser uses for a mode: `ideal`, or in
    `joints` the KKT solve of eq. (13) with sliding constraints (`qp`),
    plain eq. (15) without."""
    if Actuation(actuation) is Actuation.IDEAL:
        return PlantVariant(actuation=Actuation.IDEAL)
    return PlantVariant(actuation=Actuation.JOINTS, sliding=Sliding.QP if mode.slide else Sliding.NONE)


class FlowFactory:
    """Symbolic flows of fixed contact modes, with the gains as symbols.

    The mode's flags are numbers, so the masked rows of eq. (3) drop out of
    the expression graph; the free inputs are the state x (18,), the gain
    table (67,) (as an SX expression the caller builds) and the no-slip
    anchors (4,) (m, along the ground).
    """

    def __init__(self, biped: Any, *, options: SimOptions | None = None):
        opt = options or SimOptions()
        self.biped = biped
        self.plant = Plant(biped)
        self.baumgarte = opt.baumgarte
        self.h_min = opt.h_min
        self.blend_states = float(opt.blend_states)

    #: entries of the gain table (`walktune.plant.layout.P`)
    n_table = N_GAINS

    def parameters(self, mode: Mode, table: Any, anchors: Any) -> Any:
        """p (NP,) of the kernels for a mode: flags as numbers, table (67,)
        and anchors (4,) symbolic, level ground, no push, exact model."""
        return self.parameters_of(ca.DM(mode.flags()), table, anchors)

    def parameters_of(self, flags: Any, table: Any, anchors: Any) -> Any:
        """p (NP,) of the kernels from the mode's 20 flags (act, slide, mon,
        fwd; numbers or symbols), table (67,) and anchors (4,), and the
        simulator's numerics; every other entry is the layout's default
        (`walktune.plant.layout.P`: level flat ground, no push, exact model,
        the paper's actuators, feet that never slip), which the variants the
        optimiser uses read or ignore as the simulator's do. `P.filled`
        refuses an entry the layout does not have."""
        parts = P.filled({
            "act": flags[0:6], "slide": flags[6:12], "mon": flags[12:18], "fwd": flags[18:20],
            "gains": table, "anchors": anchors,
            "baumgarte": self.baumgarte, "h_min": self.h_min, "blend_states": self.blend_states,
        })
        return ca.vertcat(*[parts[name] for name in P.names])

    def flow(self, x: Any, mode: Mode, table: Any, anchors: Any, variant: PlantVariant, full: bool) -> Any:
        """The plant's flow of a mode: xdot (18,), and with full also the
        guards (NG,) and aux (NAUX,) (`walktune.plant.flow.Plant.flow`)."""
        return self.plant.flow(x, self.parameters(mode, table, anchors), variant, full)

    def model(self, q: Any, qd: Any) -> Any:
        """(M, hG, A, Adq, gaps, s, fall) of the model at q, qd (level ground)."""
        return self.plant.F_model(q, qd, 0.0)
