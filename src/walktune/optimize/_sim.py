"""The one adapter between `walktune.optimize` and the simulator's internals.

Everything the optimiser needs from `walktune.sim` beyond its public
`simulate` goes through here, so that a refactoring of the simulator or its
kernels touches this module only. Imported internals:
- `walktune.sim.kernels`: `_Builder` (its `flow(x, p, variant, full)`, the
  symbolic flow of one contact mode: eq. (7) with masked rows, Q_d of
  eq. (16), the torques of eq. (15), the guards and aux outputs; and its
  `F_model`), `NX`, `NG`, `AUX`, `BIG` and `gain_table`; the parameter
  vector p is assembled by name from `walktune.sim.layout.P`;
- `walktune.sim.simulator`: `_Rollout` (its `select`, the simulator's own
  choice of a consistent mode at a state) and `SimOptions`.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from walktune.sim import kernels as _K
from walktune.sim.layout import P as _P
from walktune.sim.simulator import SimOptions, _Rollout

__all__ = ["AUX", "BIG", "NG", "NX", "N_GAINS", "FlowFactory", "ModeFlags", "SimOptions", "cache_dir", "check_compiler",
           "gain_table", "select_mode"]

AUX = _K.AUX
NG = _K.NG
NX = _K.NX
BIG = _K.BIG
N_GAINS = _P.entry("gains").size
gain_table = _K.gain_table
#: the compiled-kernel cache folder and the C compiler check (`walktune.sim.kernels`)
cache_dir = _K.cache_dir
check_compiler = _K._check_compiler


@dataclass(frozen=True)
class ModeFlags:
    """A contact mode as the kernels see it: act, slide (bit masks,
    CONSTRAINTS order), fwd (bit 0 right, bit 1 left), mon (6,) 0/1 tuple."""

    act: int
    slide: int
    fwd: int
    mon: tuple

    def variant(self, actuation: str) -> str:
        if actuation == "ideal":
            return "ideal"
        return "qp" if self.slide else "joints"


def select_mode(biped, gains, actuation: str, x, *, act: int | None = None, slide: int | None = None,
                options: SimOptions | None = None) -> ModeFlags:
    """The consistent mode the simulator selects at state x (18,) after an
    event (`_Rollout.select`; no-slip anchors taken at x).

    act: the held set (bit mask) the rollout recorded after the event, or
    None. Events are located in time, so at a liftoff the leaving
    constraint's force is within the guard's threshold of 0, and a fresh
    selection (anchors at x, not the rollout's own) can keep it held. With
    act given, the mode is the first of the simulator's candidate modes
    (`walktune.sim.modes.candidate_modes`, its order of preference) that has
    this held set and is consistent, else the least violating one with it.

    slide: the sliding set (bit mask) the rollout reported for the event
    (a 'mode' event's detail), or None. At a force guard's zero the fresh
    selection can keep the force held (its no-slip anchors are x's, not the
    rollout's), so a reported set wins: the mode is (act, slide) with the
    freshly selected forward flags.
    """
    from walktune.sim import reset
    from walktune.sim.layout import AUX as _AUX
    from walktune.sim.modes import candidate_modes, violation

    opt = options or SimOptions()
    x = np.asarray(x, float)
    ro = _Rollout(biped, gains, actuation=actuation, slope=0.0, pushes=(), controller_model=None, options=opt,
                  duration=1.0, x0=x)
    m = ro.select(x, 0.0)
    if act is not None and slide is not None:
        from walktune.sim.modes import Mode

        m = Mode(int(act), int(slide), int(m.fwd))
    elif act is not None and int(m.act) != int(act):
        geo = ro.flow.geometry(x)
        cand = reset.candidates(_AUX.get(geo, "gap"), _AUX.get(geo, "gap_rate"), touch_gap=opt.touch_gap,
                                touch_vel=opt.touch_vel) | int(act)
        best, best_v = None, np.inf
        for mode in candidate_modes(cand, sliding=actuation == "joints", max_sliding=opt.max_sliding + 1,
                                    prefer=opt.prefer, fwd=m.fwd):
            if mode.act != int(act):
                continue
            _, aux = ro.flow.evaluate(x, mode)
            if not np.isfinite(aux).all():
                continue
            v = violation(mode, cand, aux, opt.sliding)
            if v < best_v:
                best, best_v = mode, v
            if v == 0.0:
                break
        if best is None:
            raise RuntimeError(f"optimize: no mode with the recorded held set {act} can be evaluated at x")
        m = best
    return ModeFlags(int(m.act), int(m.slide), int(m.fwd), tuple(float(v) for v in m.monitored()))


class FlowFactory:
    """Symbolic flows of fixed contact modes, with the gains as symbols.

    The mode's flags are numbers, so the masked rows of eq. (3) drop out of
    the expression graph; the free inputs are the state x (18,), the gain
    table (67,) (as an SX expression the caller builds) and the no-slip
    anchors (4,) (m, along the ground).
    """

    def __init__(self, biped, *, options: SimOptions | None = None):
        opt = options or SimOptions()
        self.biped = biped
        self.builder = _K._Builder(biped)
        self.baumgarte = opt.baumgarte
        self.h_min = opt.h_min
        self.blend_states = float(opt.blend_states)

    #: entries of the gain table (`walktune.sim.layout.P`)
    n_table = N_GAINS

    def parameters(self, mode: ModeFlags, table, anchors):
        """p (NP,) of the kernels for a mode: flags as numbers, table (67,)
        and anchors (4,) symbolic, level ground, no push, exact model."""
        flags = ca.DM(np.r_[[float(mode.act >> i & 1) for i in range(6)], [float(mode.slide >> i & 1) for i in range(6)],
                            [float(v) for v in mode.mon], [float(mode.fwd & 1), float(mode.fwd >> 1 & 1)]])
        return self.parameters_of(flags, table, anchors)

    def parameters_of(self, flags, table, anchors):
        """p (NP,) of the kernels from the mode's 20 flags (act, slide, mon,
        fwd; numbers or symbols), table (67,) and anchors (4,): level
        ground, no push, exact model."""
        parts = {
            "act": flags[0:6], "slide": flags[6:12], "mon": flags[12:18], "fwd": flags[18:20],
            "gains": table, "slope": 0.0, "fx": 0.0, "fy": 0.0, "anchors": anchors,
            "baumgarte": self.baumgarte, "h_min": self.h_min, "blend_states": self.blend_states,
            "err_M": ca.DM.ones(_P.entry("err_M").size), "err_A": ca.DM.ones(_P.entry("err_A").size),
        }
        if set(parts) != set(_P.names):
            raise RuntimeError(f"optimize: p's entries {sorted(parts)} differ from the layout's {list(_P.names)}")
        return ca.vertcat(*[parts[name] for name in _P.names])

    def flow(self, x, mode: ModeFlags, table, anchors, variant: str, full: bool):
        """The kernels' flow of a mode: xdot (18,), and with full also the
        guards (NG,) and aux (NAUX,) (`walktune.sim.kernels`)."""
        return self.builder.flow(x, self.parameters(mode, table, anchors), variant, full)

    def model(self, q, qd):
        """(M, hG, A, Adq, gaps, s, fall) of the model at q, qd (level ground)."""
        return self.builder.F_model(q, qd, 0.0)
