"""The first tangent kernels (kept for the bench's "before" column): CasADi's C of
CHUNK RK4 tangent steps of M columns per call (`ChunkKernels`).

These are the kernels the exact stride Jacobian ran on before the lane
kernels (`walktune.stability.sensitivity.compiled`): the stage function
f, f_x V + f_p W of the flow of eq. (7) (torques of eq. (15) or Q_d of eq.
(16)) in CasADi forward mode with M = 6 directions as a matrix, unrolled
CHUNK = 32 RK4 steps per compiled call (an MX function), plus an event
function (f, g and one column's tangents, mapped for more columns) and a
power function (eq. (15)'s positive joint power, 6 columns). CasADi prints
the tangent part once per column as scalar C: 113 000 lines for the
`joints` chunk and 96 000 for its power, which is what made their first
compile take 9-14 minutes (`docs/exact-derivatives.md`). Same interface as
`compiled.LaneKernels`: replay, event_tangent, rk4_rate, powers.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np

from walktune.codegen import toolchain
from walktune.codegen.cache import build_once, cache_dir
from walktune.codegen.functions import plant_of
from walktune.errors import CompilerError
from walktune.plant import flow as plant_flow
from walktune.plant.layout import AUX, GUARDS, NX, P
from walktune.plant.variant import PlantVariant

__all__ = ["CHUNK", "M", "ChunkKernels"]

NP = P.size
#: tangent columns per compiled call
M = 6
#: RK4 steps per compiled call
CHUNK = 32
_VERSION = "3"
_COMMON = ("-fPIC", "-shared", "-fno-math-errno")


def _cflags(variant: str) -> tuple[str, ...]:
    """`ideal`: the simulator's flags; the `joints` family at -O1 with the simulator's fast-math subset."""
    if variant == "ideal":
        return tuple(toolchain.CFLAGS[variant]) + _COMMON
    return ("-O1",) + toolchain._FAST + _COMMON


def _stage(b, variant: str, ncol: int) -> ca.Function:
    """SX: (x, p, V (18, ncol), W (NP, ncol)) -> (f (18,), f_x V + f_p W)."""
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", NP)
    V = ca.SX.sym("V", NX, ncol)
    W = ca.SX.sym("W", NP, ncol)
    f = b.flow(x, p, PlantVariant.of_name(variant), False)
    df = ca.jtimes(f, ca.vertcat(x, p), ca.vertcat(V, W))
    return ca.Function(f"wts_stage_{variant}", [x, p, V, W], [f, df], {"cse": True})


def _event(b, variant: str) -> ca.Function:
    """SX: (x, p, V (18, 1), W (NP, 1)) -> (f, g, f_x V + f_p W, g_x V + g_p W)."""
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", NP)
    V = ca.SX.sym("V", NX, 1)
    W = ca.SX.sym("W", NP, 1)
    f, g, _ = b.flow(x, p, PlantVariant.of_name(variant), True)
    y, d = ca.vertcat(x, p), ca.vertcat(V, W)
    return ca.Function(f"wts_event_{variant}", [x, p, V, W], [f, g, ca.jtimes(f, y, d), ca.jtimes(g, y, d)],
                       {"cse": True})


def _chunk(stage: ca.Function, variant: str) -> ca.Function:
    """MX: CHUNK RK4 tangent steps (the RK4 step of `walktune.codegen.integrator.rk4`)."""
    V0 = ca.MX.sym("V", NX, M)
    X = ca.MX.sym("X", NX, CHUNK)
    H = ca.MX.sym("H", 1, CHUNK)
    p = ca.MX.sym("p", NP)
    W = ca.MX.sym("W", NP, M)
    V = V0
    path = []
    for k in range(CHUNK):
        x, h = X[:, k], H[0, k]
        k1, K1 = stage(x, p, V, W)
        k2, K2 = stage(x + h / 2 * k1, p, V + h / 2 * K1, W)
        k3, K3 = stage(x + h / 2 * k2, p, V + h / 2 * K2, W)
        _, K4 = stage(x + h * k3, p, V + h * K3, W)
        V = V + h / 6 * (K1 + 2 * K2 + 2 * K3 + K4)
        path.append(V)
    return ca.Function(f"wts_chunk_{variant}", [V0, X, H, p, W], [V, ca.horzcat(*path)], ["V", "X", "H", "p", "W"],
                       ["V_next", "V_path"])


def _power(b, variant: str) -> ca.Function:
    """SX: (x, p, V (18, M), W (NP, M)) -> (sum of max(u omega, 0), its tangents (1, M))."""
    x = ca.SX.sym("x", NX)
    p = ca.SX.sym("p", NP)
    V = ca.SX.sym("V", NX, M)
    W = ca.SX.sym("W", NP, M)
    _, _, aux = b.flow(x, p, PlantVariant.of_name(variant), True)
    pw = ca.sum1(ca.fmax(AUX.get(aux, "u") * AUX.get(aux, "omega"), 0))
    return ca.Function(f"wts_power_{variant}", [x, p, V, W], [pw, ca.jtimes(pw, ca.vertcat(x, p), ca.vertcat(V, W))],
                       {"cse": True})


def _library(biped, variant: str) -> Path:
    # the plant's sources are part of the key; this module's own generated functions: _VERSION
    src = b"".join(f.read_bytes() for f in sorted(Path(plant_flow.__file__).parent.glob("*.py")))
    key = hashlib.sha1(f"{_VERSION}|{toolchain.KERNEL_VERSION}|{variant}|{M}|{CHUNK}|{biped.params!r}|"
                       f"{ca.CasadiMeta.version()}|{_cflags(variant)}|{hashlib.sha1(src).hexdigest()}|{toolchain.cpu()}"
                       .encode()).hexdigest()[:16]
    return cache_dir() / f"tangent_{variant}_{key}.so"


def _build(biped, variant: str, tmp: Path) -> Path:
    cc = toolchain.check_compiler()
    b = plant_of(biped)
    cg = ca.CodeGenerator(f"wts_{variant}.c", {"with_header": False})
    cg.add(_chunk(_stage(b, variant, M), variant))
    cg.add(_event(b, variant))
    cg.add(_power(b, variant))
    cg.generate(str(tmp) + os.sep)
    out = tmp / f"tangent_{variant}.so"
    cmd = cc.split() + list(_cflags(variant)) + [str(tmp / f"wts_{variant}.c"), "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise CompilerError(f"compiling the {variant} tangent kernels failed: {proc.stderr.strip()[-300:]}",
                            stderr=proc.stderr)
    return out


class ChunkKernels:
    """The first tangent kernels of one biped and variant (module docstring), compiled on first use."""

    def __init__(self, biped, variant: str):
        so = build_once(_library(biped, variant), lambda tmp: _build(biped, variant, Path(tmp)))
        self.chunk = ca.external(f"wts_chunk_{variant}", str(so))
        self.event = ca.external(f"wts_event_{variant}", str(so))
        self.power = ca.external(f"wts_power_{variant}", str(so))
        self.ng = GUARDS.size
        self._maps: dict = {}

    def event_tangent(self, x, p, V, W):
        """(f (18,), g (NG,), dF (18, n), dG (NG, n)) at x for the tangent columns V (18, n), W (NP, n)."""
        n = V.shape[1]
        fn = self._maps.get(n)
        if fn is None:
            fn = self._maps[n] = self.event.map(n) if n > 1 else self.event
        f, g, dF, dG = fn(x, p, V, W)
        return (np.array(f)[:, 0], np.array(g)[:, 0], np.array(dF).reshape(NX, n),
                np.array(dG).reshape(self.ng, n))

    def rk4_rate(self, x0, p, h) -> np.ndarray:
        """d/dh of the RK4 step x0 -> x0 + h/6 (k1 + 2 k2 + 2 k3 + k4) (18,), by the chain rule through its stages."""
        z = np.zeros((NP, 1))

        def f_and(x, v):  # f(x) and f_x v
            f, _, df, _ = self.event_tangent(x, p, v[:, None], z)
            return f, df[:, 0]

        k1, _ = f_and(x0, np.zeros(18))
        k2, _ = f_and(x0 + h / 2 * k1, np.zeros(18))
        k3, _ = f_and(x0 + h / 2 * k2, np.zeros(18))
        _, d2 = f_and(x0 + h / 2 * k1, k1 / 2)
        _, d3 = f_and(x0 + h / 2 * k2, k2 / 2 + h / 2 * d2)
        k4, d4 = f_and(x0 + h * k3, k3 + h * d3)
        return (k1 + 2 * k2 + 2 * k3 + k4) / 6 + h / 6 * (2 * d2 + 2 * d3 + d4)

    def replay(self, p, Xs: np.ndarray, H: np.ndarray, V: np.ndarray, W: np.ndarray,
               path: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """V after the RK4 steps from the states Xs (n, 18) of lengths H (n,) (CHUNK per call); with path also
        the tangent after every step (18, ncol, n)."""
        Xs = Xs.T
        n, C, m = Xs.shape[1], CHUNK, M
        ncol = V.shape[1]
        out = np.empty_like(V)
        Vs = np.empty((18, ncol, n)) if path else None
        for b in range(0, ncol, m):
            cols = slice(b, min(b + m, ncol))
            Vb = np.zeros((18, m))
            Wb = np.zeros((NP, m))
            w = cols.stop - cols.start
            Vb[:, :w], Wb[:, :w] = V[:, cols], W[:, cols]
            for c in range(0, n, C):
                Xc = np.zeros((18, C))
                Hc = np.zeros((1, C))
                e = min(n, c + C)
                Xc[:, :e - c] = Xs[:, c:e]
                Xc[:, e - c:] = Xs[:, e - 1:e]
                Hc[0, :e - c] = H[c:e]
                Vn, Vp = self.chunk(Vb, Xc, Hc, p, Wb)
                Vb = np.array(Vn)
                if Vs is not None:
                    Vs[:, cols, c:e] = np.array(Vp).reshape(18, C, m).transpose(0, 2, 1)[:, :w, :e - c]
            out[:, cols] = Vb[:, :w]
        return out, Vs

    def powers(self, p, Xs: np.ndarray, Vs: np.ndarray, W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The positive joint power at the samples Xs (n, 18) and its tangents (n, ncol) for the sample tangents
        Vs (18, ncol, n)."""
        Xs = Xs.T
        n, m = Xs.shape[1], M
        ncol = Vs.shape[1]
        key = ("power", n)
        fn = self._maps.get(key)
        if fn is None:
            fn = self._maps[key] = self.power.map("power_map", "serial", n, [1, 3], [])
        pw = np.empty(n)
        dpw = np.empty((n, ncol))
        for b in range(0, ncol, m):
            w = min(m, ncol - b)
            Vb = np.zeros((18, m, n))
            Vb[:, :w] = Vs[:, b:b + w]
            Wb = np.zeros((NP, m))
            Wb[:, :w] = W[:, b:b + w]
            out, dout = fn(Xs, p, Vb.transpose(0, 2, 1).reshape(18, n * m), Wb)
            pw = np.array(out).ravel()
            dpw[:, b:b + w] = np.array(dout).reshape(n, m)[:, :w]
        return pw, dpw
