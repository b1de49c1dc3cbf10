"""Compiled flows of the stride NLP: one C library per kernel variant.

The NLP's hot functions are the flow xdot of eq. (7) (in `ideal` with Q_d
of eq. (16), in `joints` with E u of eq. (15)) and the node outputs (the
guards and the joint powers u_j omega_j), evaluated at every RK4 stage of
every node with their Jacobians. In CasADi's SX virtual machine that costs
about 20 s per constraint Jacobian of a `joints` stride; compiled C costs a
small fraction of it.

Each function is generic over the contact mode, like the simulator's
kernels: the mode enters as 20 numbers (`Mode.flags`), so one library per
variant serves every phase of every stride and every gain selection (the
gains enter as the whole gain table, 67 entries). Its Jacobian with respect
to x, the table and the anchors is generated with it (CasADi's `jac_<name>`
convention, which `ca.external` finds); the flags are constants of a
phase, so their Jacobian block is declared structurally zero.

Libraries are cached in the simulator's cache folder, keyed by a hash of
the functions' serialized expression graphs, the compiler and its flags
(`walktune.codegen.toolchain`: the same compiler check, the optimiser's
`OPT_CFLAGS`), built once per machine under the cache's lock and sealed and
checked before loading as the simulator's are (`walktune.codegen.cache.build_once`:
a private folder; a damaged library is built again).
"""
from __future__ import annotations

import logging
import math
import subprocess
import sys
import time
from pathlib import Path

import casadi as ca

from walktune import interrupt
from walktune.optimize import compile_time
from walktune.codegen.build import compile_functions
from walktune.codegen.cache import build_once, valid
from walktune.codegen.names import optimizer_library_path
from walktune.codegen.toolchain import OPT_CFLAGS, OPT_FALLBACK_FLAGS, check_compiler
from walktune.optimize._sim import AUX, NX, FlowFactory
from walktune.plant.mode import N_FLAGS
from walktune.plant.variant import PlantVariant
from walktune.optimize.budget import BudgetTooShort, Deadline, TimeBudgetExceeded

log = logging.getLogger(__name__)

__all__ = ["N_FLAGS", "CompiledFlows"]

_LOADED: dict = {}


def _jacobian(f: ca.Function) -> ca.Function:
    """`jac_<name>` of an SX function f (CasADi's convention: f's inputs,
    then its nominal outputs; every output-input block), the blocks of the
    last input (the mode's flags) structurally zero."""
    inputs = f.sx_in()
    called = f(*inputs)
    outputs = list(called) if isinstance(called, (list, tuple)) else [called]
    in_names, out_names = f.name_in(), f.name_out()
    diff = ca.vertcat(*inputs[:-1])
    blocks, names = [], []
    for o, on in zip(outputs, out_names):
        J = ca.jacobian(o, diff)
        col = 0
        for i, iname in zip(inputs[:-1], in_names[:-1]):
            blocks.append(J[:, col:col + i.shape[0]])
            names.append(f"jac_{on}_{iname}")
            col += i.shape[0]
        blocks.append(ca.SX(o.shape[0], inputs[-1].shape[0]))
        names.append(f"jac_{on}_{in_names[-1]}")
    nom = [ca.SX.sym(f"out_{on}", ca.Sparsity(o.shape[0], o.shape[1])) for o, on in zip(outputs, out_names)]
    return ca.Function(f"jac_{f.name()}", inputs + nom, blocks, in_names + [f"out_{on}" for on in out_names], names,
                       {"cse": True})


class CompiledFlows:
    """flow(x (18,), table (67,), anchors (4,), flags (20,)) -> xdot (18,) and
    node(x, table, anchors, flags) -> guards (NG,), power (6,) (W: u_j
    omega_j), compiled for one variant ('ideal', 'joints', 'qp'), with
    exact Jacobians. `for_variant` builds or loads them once per process."""

    def __init__(self, flow: ca.Function, node: ca.Function, path: Path):
        self.flow, self.node, self.path = flow, node, path

    @classmethod
    def for_variant(cls, biped, variant: PlantVariant, factory: FlowFactory | None = None, *,
                    deadline: Deadline | None = None) -> CompiledFlows:
        """deadline: the command's time budget (`budget.Deadline`): a compile
        whose measured time (`compile_time`) does not fit is refused before
        it starts, and the compiler is stopped when the budget ends."""
        key0 = (repr(biped.params), variant)
        if key0 not in _LOADED:
            _LOADED[key0] = cls._build(biped, variant, factory or FlowFactory(biped), deadline or Deadline())
        return _LOADED[key0]

    @classmethod
    def _build(cls, biped, variant, ff: FlowFactory, deadline: Deadline) -> CompiledFlows:
        x, table = ca.SX.sym("x", NX), ca.SX.sym("table", ff.n_table)
        an, fl = ca.SX.sym("anchors", 4), ca.SX.sym("flags", N_FLAGS)
        p = ff.parameters_of(fl, table, an)
        xdot = ff.plant.flow(x, p, variant, False)
        _, guards, aux = ff.plant.flow(x, p, variant, True)
        variant = variant.name
        power = aux[AUX["u"]] * aux[AUX["omega"]]
        inputs, in_names = [x, table, an, fl], ["x", "table", "anchors", "flags"]
        fname, nname = f"wt_opt_flow_{variant}", f"wt_opt_node_{variant}"
        base = [ca.Function(fname, inputs, [xdot], in_names, ["xdot"], {"cse": True}),
                ca.Function(nname, inputs, [guards, power], in_names, ["guards", "power"], {"cse": True})]
        cc = check_compiler()
        flags = OPT_CFLAGS.get(variant, OPT_FALLBACK_FLAGS)
        so = optimizer_library_path(variant, base, cc, flags)
        if not valid(so):
            seconds, measured = compile_time.estimate(so.parent, variant)
            if seconds > deadline.remaining():
                raise BudgetTooShort(
                    f"{deadline.label} {deadline.max_time:g}: too short for this run: the optimiser's {variant} flows"
                    f" must first be compiled for this machine, {compile_time.describe(seconds, measured)};"
                    " run once with a longer --max-time or none (the compile is cached)")
            print(f"compiling the optimiser's {variant} flows once for this machine:"
                  f" {compile_time.describe(seconds, measured)}; cached in {so.parent}", file=sys.stderr, flush=True)

            def build(tmp: Path) -> Path:
                t0 = time.perf_counter()
                with interrupt.native_section():  # the exact Jacobians: long C++ calls
                    fns = [g for f in base for g in (f, _jacobian(f))]
                out = _compile(fns, tmp, so.name, cc, variant, flags, deadline)
                seconds = time.perf_counter() - t0
                compile_time.record(so.parent, variant, seconds)
                print(f"the optimiser's {variant} flows compiled in {seconds:.0f} s", file=sys.stderr, flush=True)
                return out

            build_once(so, build)
        else:
            print(f"the optimiser's {variant} flows: compiled before, cached in {so.parent}", file=sys.stderr,
                  flush=True)
        return cls(ca.external(fname, str(so)), ca.external(nname, str(so)), so)


def _timeout(deadline: Deadline) -> float | None:
    """The compiler's time limit, s: what is left of the budget, None without one
    (subprocess's poll takes no infinite or very large timeout)."""
    left = deadline.remaining()
    return None if math.isinf(left) else max(left, 0.0)


def _compile(fns: list, tmp: Path, name: str, cc: str, variant: str, flags: tuple, deadline: Deadline) -> Path:
    """Generate C for `fns` and compile it in the folder `tmp`
    (`walktune.codegen.build.compile_functions`); returns the library's path
    there. The compiler is stopped when `deadline` passes
    (TimeBudgetExceeded; nothing is cached)."""
    def limit() -> float | None:
        deadline.check(f"the compiler of the optimiser's {variant} flows started")
        return _timeout(deadline)

    try:
        return compile_functions(fns, tmp, f"wt_opt_{variant}", name, cc, flags,
                                 what=f"the optimiser's {variant} flows", limit=limit)
    except subprocess.TimeoutExpired:  # the compiler is killed; nothing is cached
        raise TimeBudgetExceeded(f"{deadline.label} {deadline.max_time:g} s ran out while compiling the optimiser's"
                                 f" {variant} flows (stopped; nothing cached, nothing written)") from None
