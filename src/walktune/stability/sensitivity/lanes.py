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

__all__ = ["LANES", "lane_c", "lane_parts", "prelude"]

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


def _check(fn: ca.Function) -> None:
    if not fn.is_a("SXFunction"):
        raise ValueError(f"{fn.name()}: expected an SX function")
    for i in range(fn.n_in()):
        if not fn.sparsity_in(i).is_dense():
            raise ValueError(f"{fn.name()}: input {i} is not dense")
    for i in range(fn.n_out()):
        if not fn.sparsity_out(i).is_dense():
            raise ValueError(f"{fn.name()}: output {i} is not dense")


class _Printer:
    """The C of `fn`'s instructions one at a time (`line`), with the state that printing needs: whether each work
    slot holds a lane vector or a scalar now (`lane`), and the reciprocals of scalars already computed
    (`recip`; `forget` drops them: a part of a split function computes its own)."""

    def __init__(self, fn: ca.Function, lane_in: set[int], lane_out: set[int]):
        self.fn, self.lane_in, self.lane_out = fn, lane_in, lane_out
        self.lane = [False] * fn.sz_w()
        self.recip: dict[int, str] = {}  # slot -> the variable holding 1 / its current scalar value
        self.recips: list[str] = []

    def ref(self, slot: int) -> str:
        return f"v{slot}" if self.lane[slot] else f"s{slot}"

    def forget(self) -> None:
        self.recip.clear()

    def line(self, k: int) -> list[str]:
        """The C of instruction k."""
        fn, lane, recip = self.fn, self.lane, self.recip
        op = _OP[fn.instruction_id(k)]
        ins, outs = fn.instruction_input(k), fn.instruction_output(k)
        if op == "INPUT":
            i, nz = ins
            o = outs[0]
            recip.pop(o, None)
            lane[o] = i in self.lane_in
            return [f"  memcpy(&v{o}, arg[{i}] + {nz * LANES}, sizeof v{o});" if lane[o] else f"  s{o} = arg[{i}][{nz}];"]
        if op == "OUTPUT":
            slot = ins[0]
            i, nz = outs
            if i in self.lane_out:
                if lane[slot]:
                    return [f"  memcpy(res[{i}] + {nz * LANES}, &v{slot}, sizeof v{slot});"]
                return [f"  for (l = 0; l < {LANES}; l++) res[{i}][{nz * LANES} + l] = s{slot};"]
            if lane[slot]:
                raise ValueError(f"{fn.name()}: output {i} depends on a lane input but is not a lane output")
            return [f"  res[{i}][{nz}] = s{slot};"]
        if op == "CONST":
            o = outs[0]
            recip.pop(o, None)
            lane[o] = False
            return [f"  s{o} = {_const(fn.instruction_constant(k))};"]
        if op not in _BIN and op not in _UN:
            raise ValueError(f"{fn.name()}: the operation {op} has no lane C")
        o = outs[0]
        args = list(ins[:2] if op in _BIN else ins[:1])
        is_lane = any(lane[a] for a in args)
        form = _BIN.get(op) or _UN[op]
        if op == "DIV" and lane[args[0]] and not lane[args[1]]:
            # a lane vector over a scalar (the tangent of a quotient): times the scalar's reciprocal,
            # computed once per value (one scalar division for all the lanes and all its uses)
            b = args[1]
            out = []
            if b not in recip:
                recip[b] = f"r{len(self.recips)}"
                self.recips.append(recip[b])
                out.append(f"  {recip[b]} = 1./s{b};")
            r = recip[b]
            lane[o] = True
            recip.pop(o, None)
            return out + [f"  v{o} = v{args[0]}*{r};"]
        recip.pop(o, None)
        if not is_lane:
            expr = form.format(a=f"s{args[0]}", b=f"s{args[1]}" if len(args) > 1 else "")
            lane[o] = False
            return [f"  s{o} = {expr};"]
        if op in _VEC:
            expr = form.format(a=self.ref(args[0]), b=self.ref(args[1]) if len(args) > 1 else "")
            lane[o] = True
            return [f"  v{o} = {expr};"]
        # lane by lane, with the scalar C
        ea = f"v{args[0]}[l]" if lane[args[0]] else f"s{args[0]}"
        eb = ("" if len(args) < 2 else f"v{args[1]}[l]" if lane[args[1]] else f"s{args[1]}")
        lane[o] = True
        return [f"  for (l = 0; l < {LANES}; l++) t[l] = {form.format(a=ea, b=eb)};", f"  memcpy(&v{o}, t, sizeof t);"]


def _locals(nw: int, recips: list[str]) -> list[str]:
    decl = ["  int l;", f"  double t[{LANES}];"]
    if nw:
        decl.append("  double " + ", ".join(f"s{i}" for i in range(nw)) + ";")
        decl.append("  wt_lanes " + ", ".join(f"v{i}" for i in range(nw)) + ";")
    if recips:
        decl.append("  double " + ", ".join(recips) + ";")
    return decl + ["  (void)l; (void)t;"]


def lane_c(fn: ca.Function, name: str, *, lane_in: set[int], lane_out: set[int]) -> str:
    """The C of `fn` (an SX Function with dense inputs and outputs) as the
    function `name` (module docstring): the inputs lane_in carry one value
    per lane, the outputs lane_out are written per lane (a lane output that
    does not depend on a lane input gets the same value in every lane); an
    output outside lane_out that depends on a lane input is a ValueError."""
    _check(fn)
    pr = _Printer(fn, lane_in, lane_out)
    body = [ln for k in range(fn.n_instructions()) for ln in pr.line(k)]
    head = [f"/* {fn.name()}: {fn.n_instructions()} instructions, {LANES} lanes (walktune.stability.sensitivity.lanes) */",
            f"static void {name}(const double **arg, double **res) {{"]
    return "\n".join(head + _locals(fn.sz_w(), pr.recips) + body + ["}", ""])


def prelude() -> str:
    """The C every file of lane functions starts with: the headers and the lane vector type."""
    return ("#include <math.h>\n#include <string.h>\n"
            f"typedef double wt_lanes __attribute__((vector_size({8 * LANES})));\n")


def _reads_writes(fn: ca.Function, k: int) -> tuple[tuple[int, ...], int | None]:
    """The work slots instruction k reads and the one it writes (None for an output)."""
    op = _OP[fn.instruction_id(k)]
    ins, outs = fn.instruction_input(k), fn.instruction_output(k)
    if op == "INPUT" or op == "CONST":
        return (), outs[0]
    if op == "OUTPUT":
        return (ins[0],), None
    return tuple(ins[:2] if op in _BIN else ins[:1]), outs[0]


def _cuts(rw: list[tuple[tuple[int, ...], int | None]], parts: int) -> tuple[list[int], list[set[int]]]:
    """Where a function of the instructions `rw` (each one's `_reads_writes`) split into `parts` pieces is cut
    (instruction indices, 0 first and n last) and the work slots live at each cut (read at or after it before
    they are written): within n / (4 parts) of each n j / parts, the instruction with the fewest live slots."""
    n = len(rw)
    sizes = [0] * (n + 1)
    live: set[int] = set()
    for k in range(n - 1, -1, -1):
        reads, write = rw[k]
        live.discard(write)
        live.update(reads)
        sizes[k] = len(live)
    half = max(1, n // (4 * parts))
    cuts = [0]
    for j in range(1, parts):
        lo, hi = max(cuts[-1] + 1, n * j // parts - half), min(n - 1, n * j // parts + half)
        if lo <= hi:
            cuts.append(min(range(lo, hi + 1), key=lambda k: (sizes[k], k)))
    cuts.append(n)
    at: list[set[int]] = [set() for _ in cuts]
    index = {k: i for i, k in enumerate(cuts)}
    live = set()
    for k in range(n - 1, -1, -1):
        reads, write = rw[k]
        live.discard(write)
        live.update(reads)
        if k in index:
            at[index[k]] = set(live)
    return cuts, at


def lane_parts(fn: ca.Function, name: str, *, lane_in: set[int], lane_out: set[int],
               parts: int) -> tuple[str, list[str]]:
    """`lane_c`'s function `name` split into `parts` functions that run one after the other: (the C of `name`,
    which calls them, after their declarations; the C of each part). Each part is one straight-line piece of
    the instruction list with its own variables; the work slots live where it is cut (`_cuts`) pass through two
    arrays of `name`'s (scalars and lane vectors). The parts are `noinline` and external (hidden): they may be
    compiled in separate translation units, each with the prelude before them, by compilers running at once.
    The same operations as `lane_c`'s, but a compiler combines operations within a part only (a contraction
    or reassociation across a cut is not made): the same C gives the same doubles however its parts are
    grouped into units, and round-off differences against `lane_c`'s."""
    _check(fn)
    if parts < 1:
        raise ValueError(f"parts = {parts}: expected at least 1")
    rw = [_reads_writes(fn, k) for k in range(fn.n_instructions())]
    cuts, live = _cuts(rw, parts)
    nw = fn.sz_w()
    pr = _Printer(fn, lane_in, lane_out)
    sig = "(const double **arg, double **res, double *ws, wt_lanes *wv)"
    names = [f"{name}_part{j}" for j in range(len(cuts) - 1)]
    bodies = []
    for j, pname in enumerate(names):
        pr.forget()
        first = len(pr.recips)
        lo, hi = cuts[j], cuts[j + 1]
        load = [f"  v{i} = wv[{i}];" if pr.lane[i] else f"  s{i} = ws[{i}];" for i in sorted(live[j])]
        body = [ln for k in range(lo, hi) for ln in pr.line(k)]
        written = {w for _, w in rw[lo:hi] if w is not None}
        store = [f"  wv[{i}] = v{i};" if pr.lane[i] else f"  ws[{i}] = s{i};" for i in sorted(live[j + 1] & written)]
        head = [f"/* {fn.name()} part {j + 1} of {len(names)}: instructions {lo} .. {hi - 1} */",
                f"__attribute__((noinline, visibility(\"hidden\"))) void {pname}{sig} {{"]
        bodies.append("\n".join(head + _locals(nw, pr.recips[first:]) + ["  (void)ws; (void)wv;"] + load + body
                                + store + ["}", ""]))
    decls = [f"void {pname}{sig};" for pname in names]
    main = [f"/* {fn.name()}: {fn.n_instructions()} instructions, {LANES} lanes, in {len(names)} parts "
            "(walktune.stability.sensitivity.lanes) */",
            f"static void {name}(const double **arg, double **res) {{",
            f"  double ws[{max(nw, 1)}];",
            f"  wt_lanes wv[{max(nw, 1)}];"] + [f"  {pname}(arg, res, ws, wv);" for pname in names] + ["}", ""]
    return "\n".join(decls + main), bodies

