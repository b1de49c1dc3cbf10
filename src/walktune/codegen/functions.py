"""The functions of one kernel library, built from the plant's flow.

Each variant's library holds `walktune.codegen.names.KINDS`: eval (flow, guards, aux at x), step
(one RK4 step), multi (MULTI steps), probe (a step, then the guards and aux
at its end), model (M (9x9) and A (10x9) at x: the impacts, eq. (5)), fq
(dz/dt of the adaptive integrator), dp (one Dormand-Prince step); the
library also holds `driver.c`'s wt_drive_<variant> (`walktune.sim.adaptive`).
A library specialized to one contact mode holds eval, fq and dp only, with
the mode's flags as constants (the masked rows of eq. (3) drop out; a
friction variant's also with the mode's slip signs:
`walktune.plant.friction.mode_friction_acceleration`); the 'held'
variant's also its controller kernel ctrl (the sampled controller's contact
set is the sensed one, not the plant's mode).
"""
from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np

from walktune.codegen.integrator import bogacki_shampine, dormand_prince, rk4
from walktune.codegen.names import special_name
from walktune.codegen.toolchain import SX_OPTS
from walktune.plant.aux import work_rates
from walktune.plant.flow import Plant
from walktune.plant.layout import NX, P
from walktune.plant.mode import FLAGS
from walktune.plant.variant import PlantVariant
from walktune.robot.actuation import reflected_inertia

__all__ = ["kernel_functions", "plant_of"]

_PLANTS: dict[str, Plant] = {}


def plant_of(biped: Any) -> Plant:
    """The symbolic `Plant` of a biped (built once per parameter set)."""
    key = repr(biped.params)
    if key not in _PLANTS:
        _PLANTS[key] = Plant(biped)
    return _PLANTS[key]


def kernel_functions(plant: Plant, variant: PlantVariant, flags: Any = None, slip: Any = None) -> list[ca.Function]:
    """The functions of one variant, in KINDS order; with flags (20,) (the
    P entries act, slide, mon, fwd of one contact mode) only eval, fq and
    dp of the variant specialized to that mode (`special_name`): the
    flags are constants, so the masked rows of eq. (3) drop out of the
    graph (p's flag entries are then ignored). A friction variant's mode
    also has its slip signs (2,), the P entry "slip", as constants (given
    with flags, for those variants only; `walktune.plant.friction`)."""
    if flags is not None and (slip is not None) != variant.friction:
        raise ValueError(f"kernel_functions: {variant.name} specialized {'with' if slip is not None else 'without'}"
                         " slip signs (a friction variant's mode has them, the others' not)")
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", P.size)
    name = variant.name
    pf = p
    if flags is not None:
        name = special_name(variant.name, flags, slip)
        pf = ca.vertcat(ca.DM(np.asarray(flags, float)), p[FLAGS.stop:])
        if slip is not None:
            sl = P.slice("slip")
            pf = ca.vertcat(pf[:sl.start], ca.DM(np.asarray(slip, float)), pf[sl.stop:])
    xdot, guards, aux = plant.flow(x, pf, variant, True)
    full = ca.Function(f"wt_eval_{name}", [x, p], [xdot, guards, aux],
                       ["x", "p"], ["xdot", "guards", "aux"], dict(SX_OPTS))
    # the stage: z = (x, work integrals), dz/dt (one SX function for both
    # integrators: half the C of two, so a first run compiles faster)
    fq = ca.Function(f"wt_fq_{name}", [x, p], [ca.vertcat(xdot, work_rates(aux))], ["x", "p"], ["zdot"],
                     dict(SX_OPTS))
    if flags is not None:
        if variant.sampled:  # the sampled controller's kernel: its contact set is the sensed one, written into
            # p's flags by the driver at each sample (driver_sampled.c), not the plant's mode: specialized to the
            # sets it mostly is (the mode's, and the mode's less one constraint: the release tests), else generic
            return [full, fq, dormand_prince(name, fq, full), bogacki_shampine(name, fq, full),
                    _controller(plant, name, x, p, _sensed_sets(flags))]
        return [full, fq, dormand_prince(name, fq, full)]
    dp = dormand_prince(name, fq, full)
    step, multi, probe = rk4(name, fq, full)
    M, _, A = plant.model_terms(x, p, variant)[:3]
    if variant.actuators:  # the impacts of eq. (5) see the robot's rotors too
        M = reflected_inertia(M, plant.E, P.get(p, "rotor"))
    model = ca.Function(f"wt_model_{name}", [x, p], [M, A], ["x", "p"], ["M", "A"], dict(SX_OPTS))
    if variant.sampled:  # the sampled controller the compiled driver calls (driver_sampled.c, WT_HELD)
        return [full, step, multi, probe, model, fq, dp, bogacki_shampine(name, fq, full), _controller(plant, name, x, p)]
    return [full, step, multi, probe, model, fq, dp]


_CTRL_OUT = ["u", "H", "r", "lam0", "L", "watch"]
_ACT = P.slice("act")


def _sensed_sets(flags: Any) -> tuple[int, ...]:
    """The contact sets (bit masks) a mode-specialized controller kernel holds as constants: the mode's act
    (flags[act]), then act less each one of its constraints (what wt_sense's release test asks for)."""
    act = sum(int(round(float(flags[_ACT.start - FLAGS.start + i]))) << i for i in range(6))
    return tuple(dict.fromkeys([act] + [act & ~(1 << j) for j in range(6) if act >> j & 1]))


def _controller(plant: Plant, name: str, x: ca.SX, p: ca.SX, sensed: tuple[int, ...] = ()) -> ca.Function:
    """wt_ctrl_<name>: u of eq. (15) and the terms of eq. (13)'s QP (`Plant.controller_qp`) at x for the
    contact set of p's act flags. With `sensed` (bit masks): a switch on p's act that runs the terms with
    that set as constants (the masked rows of eq. (3) drop out) when p's act is one of them, else the
    generic terms; only the branch taken runs (casadi's Function.conditional)."""
    generic = ca.Function(f"wt_ctrl_{name}" if not sensed else f"wt_ctrl_{name}_any", [x, p],
                          list(plant.controller_qp(x, p)), ["x", "p"], _CTRL_OUT, dict(SX_OPTS))
    if not sensed:
        return generic
    cases = []
    for act in sensed:
        pa = ca.vertcat(p[:_ACT.start], ca.DM([float(act >> i & 1) for i in range(6)]), p[_ACT.stop:])
        cases.append(ca.Function(f"wt_ctrl_{name}_s{act}", [x, p], list(plant.controller_qp(x, pa)), ["x", "p"],
                                 _CTRL_OUT, dict(SX_OPTS)))
    xm, pm = ca.MX.sym("x", NX), ca.MX.sym("p", P.size)
    bits = sum(pm[_ACT.start + i] * 2 ** i for i in range(6))
    case = -1 + sum((k + 1) * (bits == act) for k, act in enumerate(sensed))  # -1: none of them (generic)
    switch = ca.Function.conditional(f"wt_ctrl_{name}_switch", cases, generic)
    outs: list[ca.MX] = switch.call([case, xm, pm])
    return ca.Function(f"wt_ctrl_{name}", [xm, pm], outs, ["x", "p"], _CTRL_OUT)
