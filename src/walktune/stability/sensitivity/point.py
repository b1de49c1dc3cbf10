"""The plant's flow, guards and joint power with their tangents along one direction, as SX functions.

The expressions the lane kernels are generated from (`compiled`: compiled
for several directions at once): the flow of eq. (7) with the torques of
eq. (15) or Q_d of eq. (16) and the guards of `walktune.plant.flow.Plant`,
and the positive joint power that cot_positive integrates, in one function
per contact mode (the power shares the torques' expressions with the flow:
76 more operations on a mode's 13 600-18 500). The compiled libraries are
keyed by this module's source (`compiled.library_path`).
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from walktune.codegen.functions import plant_of
from walktune.plant.layout import AUX, NX, P
from walktune.plant.mode import FLAGS
from walktune.plant.variant import PlantVariant

__all__ = ["point_function", "power_function"]

NP = P.size


def point_function(biped, variant: str, flags=None) -> ca.Function:
    """SX: (x (18,), p (NP,), v (18,), w (NP,)) -> (f (18,), f_x v + f_p w, g (NG,), g_x v + g_p w, pw (1,),
    pw_x v + pw_p w): the flow of eq. (7), the guards and the positive joint power (`_positive_power`), each
    with its tangent along (v, w); dense outputs. flags (N_FLAGS,): the contact mode's act, slide, mon, fwd
    as constants (as `walktune.codegen.functions.kernel_functions` specializes the simulator's kernels; p's
    flag entries are then ignored), or None (generic)."""
    b = plant_of(biped)
    x, p, v, w = ca.SX.sym("x", NX), ca.SX.sym("p", NP), ca.SX.sym("v", NX), ca.SX.sym("w", NP)
    pf = p if flags is None else ca.vertcat(ca.DM(np.asarray(flags, float)), p[FLAGS.stop:])
    f, g, aux = b.flow(x, pf, PlantVariant.of_name(variant), True)
    pw = _positive_power(aux)
    y, d = ca.vertcat(x, p), ca.vertcat(v, w)
    outs = [f, ca.jtimes(f, y, d), g, ca.jtimes(g, y, d), pw, ca.jtimes(pw, y, d)]
    return ca.Function(f"wts_point_{variant}", [x, p, v, w], [ca.densify(o) for o in outs], {"cse": True})


def _positive_power(aux):
    """The positive joint power of eq. (15)'s torques u at the joint rates omega, the sum of max(u omega, 0)
    over the joints that cot_positive integrates (`walktune.sim.metrics`)."""
    return ca.sum1(ca.fmax(AUX.get(aux, "u") * AUX.get(aux, "omega"), 0))


def power_function(biped, variant: str) -> ca.Function:
    """SX: (x, p, v, w) -> (pw (1,), pw_x v + pw_p w): the positive joint power of eq. (15)'s torques, the sum
    of max(u omega, 0) over the joints that cot_positive integrates (`walktune.sim.metrics`), and its tangent,
    generic (the flags in p). Not compiled (the mode libraries hold the power: `point_function`); the tests'
    reference for their power outputs."""
    b = plant_of(biped)
    x, p, v, w = ca.SX.sym("x", NX), ca.SX.sym("p", NP), ca.SX.sym("v", NX), ca.SX.sym("w", NP)
    _, _, aux = b.flow(x, p, PlantVariant.of_name(variant), True)
    pw = _positive_power(aux)
    return ca.Function(f"wts_power_{variant}", [x, p, v, w],
                       [ca.densify(pw), ca.densify(ca.jtimes(pw, ca.vertcat(x, p), ca.vertcat(v, w)))],
                       {"cse": True})
