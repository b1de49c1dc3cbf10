"""The plant's model terms and the compiled tangent kernels, as the exact derivatives use them.

With `walktune.stability.sensitivity.point` (the flow of eq. (7) with the
torques of eq. (15) or Q_d of eq. (16), the guards and the joint power,
with their tangents: what the lane kernels are generated from), this is
where `walktune.stability.sensitivity` reads the plant's symbolic physics;
everything else in the package works on the functions handed out here.

`PlantFunctions` of a biped and variant:
- `kernels(kind, p)`: the compiled tangent kernels of the contact mode of
  p's flags, `compiled.LaneKernels` (the default: `replay` of a phase's
  RK4 steps, `event_tangent`, `rk4_rate`; one library for a mode and its
  left-right mirror image, the mirror image evaluated through it by
  `mirror.MirroredLaneKernels`: `library_for`), or with kind "chunk" the first
  CasADi-generated ones (`chunked.ChunkKernels`, generic; kept for the
  bench's before-and-after); `power_kernels`: the joint power's tangent
  along samples (cot_positive's integrand: in the lanes, the `powers` of
  the samples' contact mode's library, the one their replay ran on);
- `impact`: eq. (5) with the active rows held fixed (a 0/1 mask),
  qd+ = qd - M^-1 A^T (A M^-1 A^T)^-1 A qd, and its Jacobian in (q, qd);
- `tangential`: the Jacobian of the contact points' positions along the
  ground (the no-slip anchors of a newly held point);
- `model` (M and A of eqs. (3) and (5)) and `rows_rate` (d(A qd)/dq: the
  chart's velocity rows);
- `projection`: the arriving points' move onto the ground before an impact
  (`walktune.sim.surface.onto_surface`) and its whole Jacobian in q, and
  `gaps` (eq. (3)'s gaps, CONSTRAINTS order).
"""
from __future__ import annotations

import functools

import casadi as ca

from walktune.model.symbolic import build_expressions
from walktune.plant.layout import GUARDS, NX, P
from walktune.plant.symlinalg import chol_upper, solve_R, solve_RT, spd_solve
from walktune.plant.variant import PlantVariant
from walktune.stability.sensitivity.chunked import ChunkKernels
from walktune.stability.sensitivity import mirror as lane_mirror
from walktune.stability.sensitivity.compiled import LaneKernels, flags_of, library_path, mode_key
from walktune.stability.sensitivity.point import point_function

__all__ = ["KERNELS", "NP", "NX", "PlantFunctions", "functions_for"]

NP = P.size
#: the tangent kernels: lanes (`compiled.LaneKernels`, the default) or chunk (`chunked.ChunkKernels`)
KERNELS = ("lanes", "chunk")


class PlantFunctions:
    """The functions of one biped and variant (module docstring); the model's (impact, tangential, model,
    rows_rate) are the biped's, shared by its variants."""

    def __init__(self, biped, variant: str):
        self.biped, self.variant = biped, variant
        self._kernels: dict = {}
        self._paths: dict = {}  # the flags' bytes -> the lane library's path
        self._mirrored: dict = {}  # the flags' bytes -> `mirrored`
        self._loaded: dict = {}  # (the flags' bytes, mirrored) -> its loaded LaneKernels or MirroredLaneKernels
        m = _model_functions(repr(biped.params), biped)
        #: (q, qd, rows (10,), slope) -> (qd+, d qd+ / d(q, qd) (9, 18))
        self.impact = m["impact"]
        #: (q, slope) -> d s / dq (4, 9) of the contact points' positions s along the ground
        self.tangential = m["tangential"]
        #: (q, slope) -> (M (9, 9), A (10, 9))
        self.model = m["model"]
        #: (q, qd, slope) -> d(A qd)/dq (10, 9): the velocity rows' change with the configuration
        self.rows_rate = m["rows_rate"]
        #: (q, below (4,), rows (10,), slope) -> (q+, d q+ / dq (9, 9)): the points flagged in below moved onto the
        #: ground with the rows flagged in rows (theirs and the held ones) as `onto_surface` moves them
        self.projection = m["projection"]
        #: (q, slope) -> the gaps (6,) of eq. (3) (CONSTRAINTS order; m, and rad for the knees)
        self.gaps = m["gaps"]
        self.ng = GUARDS.size

    def kernels(self, kind: str = "lanes", p=None, *, mirror: bool = True):
        """The compiled tangent kernels of this variant (built, and compiled once per machine, on first use):
        'lanes' (`compiled.LaneKernels`, specialized to the contact mode of p's flags; with mirror, a mode that
        is not `mirror.canonical` through its mirror image's library, `mirror.MirroredLaneKernels`: the library
        of `library_for`) or 'chunk' (`chunked.ChunkKernels`, the first ones, generic)."""
        if kind not in KERNELS:
            raise ValueError(f"kernels = {kind!r}: expected one of {', '.join(KERNELS)}")
        if kind == "chunk":
            if "chunk" not in self._kernels:
                self._kernels["chunk"] = ChunkKernels(self.biped, self.variant)
            return self._kernels["chunk"]

        flags = flags_of(p)
        key = (flags.tobytes(), mirror and self.mirrored(p))
        k = self._loaded.get(key)
        if k is None:
            if key[1]:
                pm = lane_mirror.mirror_p(p)
                k = lane_mirror.MirroredLaneKernels(self.kernels("lanes", pm, mirror=False), flags_of(pm))
            else:
                so, build = self.lane_library(p)
                k = self._kernels.get(so)
                if k is None:
                    k = self._kernels[so] = LaneKernels(so, build)
            self._loaded[key] = k
        return k

    def has_kernels(self, p, *, mirror: bool = True) -> bool:
        """True if the lane kernels `kernels("lanes", p, mirror=mirror)` of the contact mode of p's flags are loaded
        in this process (their library compiled and checked: `compiled.ensure` need not look at it again)."""
        return (flags_of(p).tobytes(), mirror and self.mirrored(p)) in self._loaded

    def mirrored(self, p) -> bool:
        """True when `kernels(p)` evaluates the contact mode of p's flags through its mirror image's library
        (`mirror.canonical` is False for it; the mirror `available`)."""
        flags = flags_of(p)
        m = self._mirrored.get(flags.tobytes())
        if m is None:
            m = self._mirrored[flags.tobytes()] = lane_mirror.available(self.biped) and not lane_mirror.canonical(flags)
        return m

    def library_for(self, p):
        """(path, SX builder) of the lane library that `kernels(p)` loads: the contact mode's own
        (`lane_library`) or, when `mirrored`, its mirror image's (what `compiled.ensure` is given)."""
        return self.lane_library(lane_mirror.mirror_p(p) if self.mirrored(p) else p)

    def lane_library(self, p):
        """(path, SX builder) of the contact mode's own lane library of p's flags (`compiled.ensure` builds
        several at once)."""
        flags = flags_of(p)
        fkey = flags.tobytes()
        so = self._paths.get(fkey)
        if so is None:
            so = self._paths[fkey] = library_path(self.biped, self.variant, "lanes", mode_key(flags))
        return so, functools.partial(point_function, self.biped, self.variant, flags)

    def power_kernels(self, kind: str = "lanes"):
        """The kernels whose `powers(p, ...)` give the positive joint power and its tangent along samples:
        'lanes' (`_ModePowers`: those of the lane library of the contact mode of p's flags) or 'chunk'."""
        if kind == "chunk":
            return self.kernels("chunk")
        return _ModePowers(self)


class _ModePowers:
    """`powers` of the lane library of the contact mode of p's flags (`compiled.LaneKernels.powers`)."""

    def __init__(self, functions: PlantFunctions):
        self._functions = functions

    def powers(self, p, Xs, Vs, W):
        """The positive joint power at the samples Xs (n, 18) and its tangents (n, ncol) (`LaneKernels.powers`)."""
        return self._functions.kernels("lanes", p).powers(p, Xs, Vs, W)


@functools.lru_cache(maxsize=8)
def _model_functions(key: str, biped) -> dict:
    """The biped's impact, tangential, model and rows_rate functions (SX; `PlantFunctions`), built once per
    biped (key: repr of its parameters)."""
    e = build_expressions(biped.params)
    q, qd, slope = e.q, e.qd, e.slope
    rows = ca.SX.sym("rows", 10)
    Mm, A = e.M, e.A
    R = chol_upper(Mm)
    Ct = solve_RT(R, (A * ca.repmat(rows, 1, 9)).T)
    G = Ct.T @ Ct + ca.diag(1 - rows)
    lam = spd_solve(G, -(rows * (A @ qd)))
    qd_plus = qd + solve_R(R, Ct @ lam)  # eq. (5) with the rows `rows` held: A qd+ = 0 on them
    z = ca.vertcat(q, qd)
    # the move onto the ground (walktune.sim.surface): dq = M^-1 C^T (C M^-1 C^T)^-1 r, r = -gap on the rows of
    # the points below, 0 on the held rows; here with every term's change in q, where onto_surface's derivative
    # keeps M and C at the event's q
    below = ca.SX.sym("below", 4)
    Cp = solve_RT(R, (A * ca.repmat(rows, 1, 9)).T)
    Gp = Cp.T @ Cp + ca.diag(1 - rows)
    r = ca.vertcat(-below * e.gaps[:4], ca.SX.zeros(6))
    q_on = q + solve_R(R, Cp @ spd_solve(Gp, r))
    return {"impact": ca.Function("wts_impact", [q, qd, rows, slope], [qd_plus, ca.jacobian(qd_plus, z)]),
            "tangential": ca.Function("wts_tangential", [q, slope], [ca.jacobian(e.tangential, q)]),
            "model": ca.Function("wts_model", [q, slope], [Mm, A]),
            "rows_rate": ca.Function("wts_rows_rate", [q, qd, slope], [ca.jacobian(A @ qd, q)]),
            "projection": ca.Function("wts_projection", [q, below, rows, slope], [q_on, ca.jacobian(q_on, q)]),
            "gaps": ca.Function("wts_gaps", [q, slope], [e.gaps])}


_CACHE: dict = {}


def functions_for(biped, variant) -> PlantFunctions:
    """The (cached) `PlantFunctions` of a biped and variant (a name or a `PlantVariant`)."""
    variant = variant.name if isinstance(variant, PlantVariant) else str(variant)
    key = (repr(biped.params), variant)
    if key not in _CACHE:
        _CACHE[key] = PlantFunctions(biped, variant)
    return _CACHE[key]


def anchors_slice() -> slice:
    """The no-slip anchors' entries of p."""
    return P.slice("anchors")
