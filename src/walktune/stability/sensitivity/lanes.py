"""C for a CasADi SX function evaluated for several tangent directions at once (`lane_c`).

A forward-mode tangent of one direction, (x, p, v) -> (f, f_x v), is an SX
function whose instructions split into those that depend on the direction
v (the tangent part) and those that do not (the primal part, f and its
intermediates). `lane_c` prints its instruction list as C in which every
direction-dependent variable is a vector of LANES doubles (GCC's vector
extension: 4 doubles, one AVX2 register) and every other one a scalar:
one call evaluates the function for LANES directions, the primal part once.
CasADi's own code generator, given LANES directions (`jtimes` with a
matrix), prints the tangent part LANES times over as scalars: four to six
times the C (the compile time grows faster than the size) for the same
arithmetic, without the vector instructions.

The arithmetic is CasADi's operation by operation (the same expressions as
its generated C: `casadi_sq`, `casadi_sign`, ... spelled out), so the
result agrees with `Function.__call__` to round-off; a lane vector divided
by a scalar is multiplied by the scalar's reciprocal (one scalar division
per value instead of a vector division per use). An operation on lane
vectors that the vector extension has no operator for runs lane by lane.

Layout of the generated function `void NAME(const double **arg, double
**res)`: arg[i] / res[i] point to the dense nonzeros of input / output i
(column-major); for a lane input or output, LANES doubles per nonzero,
the lanes innermost (entry k of lane l at [k * LANES + l]).
"""
from __future__ import annotations

import math

import casadi as ca

__all__ = ["LANES", "lane_c", "prelude"]

#: directions per call (the vector width of the generated C)
LANES = 4

_OP = {getattr(ca, n): n[3:] for n in dir(ca) if n.startswith("OP_")}
#: scalar C of a binary / unary operation (CasADi's casadi_math printing)
_BIN = {"ADD": "({a}+{b})", "SUB": "({a}-{b})", "MUL": "({a}*{b})", "DIV": "({a}/{b})", "POW": "pow({a},{b})",
        "CONSTPOW": "pow({a},{b})", "LT": "({a}<{b})", "LE": "({a}<={b})", "EQ": "({a}=={b})",
        "NE": "({a}!={b})", "AND": "({a}&&{b})", "OR": "({a}||{b})", "FMOD": "fmod({a},{b})",
        "COPYSIGN": "copysign({a},{b})", "IF_ELSE_ZERO": "({a}?{b}:0)", "FMIN": "fmin({a},{b})",
        "FMAX": "fmax({a},{b})", "ATAN2": "atan2({a},{b})", "HYPOT": "hypot({a},{b})"}
_UN = {"ASSIGN": "{a}", "NEG": "(-{a})", "EXP": "exp({a})", "LOG": "log({a})", "SQRT": "sqrt({a})",
       "SQ": "({a}*{a})", "TWICE": "(2.*{a})", "SIN": "sin({a})", "COS": "cos({a})", "TAN": "tan({a})",
       "ASIN": "asin({a})", "ACOS": "acos({a})", "ATAN": "atan({a})", "NOT": "(!{a})", "FLOOR": "floor({a})",
       "CEIL": "ceil({a})", "FABS": "fabs({a})", "SIGN": "({a}<0?-1.:({a}>0?1.:{a}))", "ERF": "erf({a})",
       "INV": "(1./{a})", "SINH": "sinh({a})", "COSH": "cosh({a})", "TANH": "tanh({a})", "ASINH": "asinh({a})",
       "ACOSH": "acosh({a})", "ATANH": "atanh({a})", "LOG1P": "log1p({a})", "EXPM1": "expm1({a})"}
#: operations the vector extension does exactly as the scalar C (element by element)
_VEC = {"ADD", "SUB", "MUL", "DIV", "NEG", "SQ", "TWICE", "INV", "ASSIGN"}


def _const(v: float) -> str:
    if math.isnan(v):
        return "NAN"
    if math.isinf(v):
        return "INFINITY" if v > 0 else "(-INFINITY)"
    return repr(float(v))


def lane_c(fn: ca.Function, name: str, *, lane_in: set[int], lane_out: set[int]) -> str:
    """The C of `fn` (an SX Function with dense inputs and outputs) as the
    function `name` (module docstring): the inputs lane_in carry one value
    per lane, the outputs lane_out are written per lane (a lane output that
    does not depend on a lane input gets the same value in every lane); an
    output outside lane_out that depends on a lane input is a ValueError."""
    if not fn.is_a("SXFunction"):
        raise ValueError(f"{fn.name()}: expected an SX function")
    for i in range(fn.n_in()):
        if not fn.sparsity_in(i).is_dense():
            raise ValueError(f"{fn.name()}: input {i} is not dense")
    for i in range(fn.n_out()):
        if not fn.sparsity_out(i).is_dense():
            raise ValueError(f"{fn.name()}: output {i} is not dense")
    nw = fn.sz_w()
    lane = [False] * nw  # what each work slot holds now: a lane vector or a scalar
    recip: dict[int, str] = {}  # slot -> the variable holding 1 / its current scalar value
    recips: list[str] = []
    body: list[str] = []

    def ref(slot: int) -> str:
        return f"v{slot}" if lane[slot] else f"s{slot}"

    for k in range(fn.n_instructions()):
        op = _OP[fn.instruction_id(k)]
        ins, outs = fn.instruction_input(k), fn.instruction_output(k)
        if op == "INPUT":
            i, nz = ins
            o = outs[0]
            recip.pop(o, None)
            if i in lane_in:
                lane[o] = True
                body.append(f"  memcpy(&v{o}, arg[{i}] + {nz * LANES}, sizeof v{o});")
            else:
                lane[o] = False
                body.append(f"  s{o} = arg[{i}][{nz}];")
        elif op == "OUTPUT":
            slot = ins[0]
            i, nz = outs
            if i in lane_out:
                if lane[slot]:
                    body.append(f"  memcpy(res[{i}] + {nz * LANES}, &v{slot}, sizeof v{slot});")
                else:
                    body.append(f"  for (l = 0; l < {LANES}; l++) res[{i}][{nz * LANES} + l] = s{slot};")
            else:
                if lane[slot]:
                    raise ValueError(f"{fn.name()}: output {i} depends on a lane input but is not a lane output")
                body.append(f"  res[{i}][{nz}] = s{slot};")
        elif op == "CONST":
            o = outs[0]
            recip.pop(o, None)
            lane[o] = False
            body.append(f"  s{o} = {_const(fn.instruction_constant(k))};")
        elif op in _BIN or op in _UN:
            o = outs[0]
            args = list(ins[:2] if op in _BIN else ins[:1])
            is_lane = any(lane[a] for a in args)
            form = _BIN.get(op) or _UN[op]
            if op == "DIV" and lane[args[0]] and not lane[args[1]]:
                # a lane vector over a scalar (the tangent of a quotient): times the scalar's reciprocal,
                # computed once per value (one scalar division for all the lanes and all its uses)
                b = args[1]
                if b not in recip:
                    recip[b] = f"r{len(recips)}"
                    recips.append(recip[b])
                    body.append(f"  {recip[b]} = 1./s{b};")
                r = recip[b]
                lane[o] = True
                recip.pop(o, None)
                body.append(f"  v{o} = v{args[0]}*{r};")
                continue
            recip.pop(o, None)
            if not is_lane:
                expr = form.format(a=f"s{args[0]}", b=f"s{args[1]}" if len(args) > 1 else "")
                lane[o] = False
                body.append(f"  s{o} = {expr};")
            elif op in _VEC:
                expr = form.format(a=ref(args[0]), b=ref(args[1]) if len(args) > 1 else "")
                lane[o] = True
                body.append(f"  v{o} = {expr};")
            else:  # lane by lane, with the scalar C
                ea = f"v{args[0]}[l]" if lane[args[0]] else f"s{args[0]}"
                eb = ("" if len(args) < 2 else f"v{args[1]}[l]" if lane[args[1]] else f"s{args[1]}")
                lane[o] = True
                body.append(f"  for (l = 0; l < {LANES}; l++) t[l] = {form.format(a=ea, b=eb)};")
                body.append(f"  memcpy(&v{o}, t, sizeof t);")
        else:
            raise ValueError(f"{fn.name()}: the operation {op} has no lane C")
    decl = [f"/* {fn.name()}: {fn.n_instructions()} instructions, {LANES} lanes (walktune.stability.sensitivity.lanes) */",
            f"static void {name}(const double **arg, double **res) {{",
            "  int l;",
            f"  double t[{LANES}];"]
    if nw:
        decl.append("  double " + ", ".join(f"s{i}" for i in range(nw)) + ";")
        decl.append("  wt_lanes " + ", ".join(f"v{i}" for i in range(nw)) + ";")
    if recips:
        decl.append("  double " + ", ".join(recips) + ";")
    decl.append("  (void)l; (void)t;")
    return "\n".join(decl + body + ["}", ""])


def prelude() -> str:
    """The C every file of lane functions starts with: the headers and the lane vector type."""
    return ("#include <math.h>\n#include <string.h>\n"
            f"typedef double wt_lanes __attribute__((vector_size({8 * LANES})));\n")
