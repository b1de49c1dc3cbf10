"""The lane kernels of the exact derivatives (`LaneKernels`): one library per biped, variant and contact mode.

A library is the generated lane function `wts_point` (`lanes.lane_c` of
`point.point_function`: at a state, the flow of eq. (7) with the torques
of eq. (15) or Q_d of eq. (16), the guards and the positive joint power
(cot_positive's integrand), each with its tangent, for `lanes.LANES`
directions at once) and the hand-written loops of `tangent.c` around it
(the RK4 steps' tangents of a whole phase in one call, d/dh of a located
RK4 step, the power's tangent at a phase's samples), called through
ctypes: no Python per step. The function is specialized to the phase's
contact mode (its flags act, slide, mon, fwd as constants, as the
simulator's specialized kernels: the masked rows of eq. (3) drop out,
2-3.3x fewer operations than the generic kernel with the flags in p); the
mode's flags in p are then ignored. The power shares the torques'
expressions with the flow (76 more operations per evaluation): a generic
power library of its own per variant (flags in p: 23 000 operations for
`joints`, 35 000 for `qp1`, 11 and 39 s of CPU to compile) took longer
to compile than the stride's largest mode library and ran after them.

Each library compiles once per machine into the kernel cache
(`walktune.codegen.cache.build_once`: sealed like the simulator's, one
compiler per library across processes), at `CFLAGS`, the lane function
in parts (`lanes.lane_parts`, `PART_INSTRUCTIONS` operations each: gcc's
register allocator takes superlinear time over one long function) grouped
into `UNITS` translation units compiled at once; `ensure` compiles
the missing libraries of a stride in parallel (`JOBS` at a time, each as
soon as its C is generated) before its replay; a mode's left-right mirror image
is evaluated through the same library (`walktune.stability.sensitivity.mirror`:
one library for a pair of modes). The tangent columns of one
call are the lanes: more columns run in groups of LANES (the primal flow
once per group and stage).
"""
from __future__ import annotations

import ctypes
import hashlib
import subprocess
from collections.abc import Callable, Iterable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca
import numpy as np

from walktune.codegen import toolchain
from walktune.codegen.cache import build_once, cache_dir, valid
from walktune.errors import CompilerError, SimulationError
from walktune.plant.layout import GUARDS, NX, P
from walktune.plant.mode import FLAGS
from walktune.stability.sensitivity import lanes

__all__ = ["CFLAGS", "JOBS", "PART_INSTRUCTIONS", "UNITS", "LaneKernels", "ensure", "library_path", "mode_key", "parts",
           "source"]

NP, NG, L = P.size, GUARDS.size, lanes.LANES
#: bump when `source` prints other C (the generated functions and the loops are keyed by their sources)
_VERSION = "3"  # 3: the lane function in parts, compiled in units; 2: the joint power in the mode's library
_LOOPS = Path(__file__).with_name("tangent.c")
#: -O2 with the machine's vector instructions (AVX2: one lane vector per register) and the simulator's
#: fast-math subset (reassociation and reciprocals, NaN checks kept; `walktune.codegen.toolchain`). Compiled
#: position-independent (-fPIC) unit by unit (-c), then linked with -shared. A lane function is compiled in
#: parts of about PART_INSTRUCTIONS operations (`lanes.lane_parts`): gcc's register allocator is most of the
#: compile of one straight-line function of 10 000-18 500 operations (45-67 % in "LRA hard reg assignment")
#: and grows faster than its length; in parts of 300, a `qp1` mode compiles at -O2 in 4.4 s of CPU instead of
#: 10.5 s at -O1 unsplit, and replays as fast (`docs/optimisation.md`). The register allocator's search is
#: bounded as well (at most 50 reload pseudos at once, gcc's default 500: register allocation moves no
#: arithmetic)
CFLAGS = ("-O2", "-march=native", "-fno-trapping-math", "-fno-signed-zeros", "-fassociative-math",
          "-freciprocal-math", "-fno-math-errno", "--param=lra-max-considered-reload-pseudos=50", "-fPIC")
#: operations per part of a lane function (`parts`)
PART_INSTRUCTIONS = 300
#: translation units per library, compiled at once (`source`): the largest library's compile on both cores
UNITS = 2
#: compilers run at once by `ensure`
JOBS = 2
_DP = ctypes.c_void_p  # double *: an array's address (`_ptr`)
_INT = ctypes.c_longlong


def mode_key(flags) -> str:
    """The contact mode of p's flag entries (act, slide, mon, fwd; N_FLAGS 0/1 values) as a name part
    ('a19s1m63f1'), or 'generic' for None."""
    if flags is None:
        return "generic"
    f = [int(round(float(v))) for v in flags]
    bits = [sum(f[o + i] << i for i in range(n)) for o, n in ((0, 6), (6, 6), (12, 6), (18, 2))]
    return "a{}s{}m{}f{}".format(*bits)


def _sources_digest() -> str:
    """A digest of the sources the lane functions are generated from: the plant, model, controller and robot
    packages (the flow of eq. (7) and its torques), this package's expressions (`point`), generator
    (`lanes`) and loops (tangent.c)."""
    root = Path(__file__).parents[2]
    files = [f for d in ("plant", "model", "controller", "robot") for f in sorted((root / d).glob("*.py"))]
    files += [_LOOPS, Path(lanes.__file__), Path(__file__).with_name("point.py")]
    return hashlib.sha1(b"".join(f.read_bytes() for f in files)).hexdigest()


_DIGEST: list[str] = []


def library_path(biped, variant: str, kind: str, mode: str) -> Path:
    """The cache path of a lane library (kind 'lanes'; mode: `mode_key`): keyed by the sources it
    is generated from, the parts' length, the flags, the machine and casadi's version (no symbolic work: a warm
    cache loads it at once; not by `UNITS`, which changes no double)."""
    if not _DIGEST:
        _DIGEST.append(_sources_digest())
    key = hashlib.sha1("|".join((_VERSION, kind, toolchain.KERNEL_VERSION, variant, mode, str(L), str(PART_INSTRUCTIONS),
                                 repr(biped.params), ca.CasadiMeta.version(), repr(CFLAGS), toolchain.cpu(),
                                 _DIGEST[0])).encode()).hexdigest()[:16]
    return cache_dir() / f"{kind}_{variant}_{mode}_{key}.so"


def source(fn: ca.Function, units: int | None = None) -> list[str]:
    """A library's C, as `units` translation units (default `UNITS`; fewer when there are fewer parts): the lane
    function of `fn` (`point.point_function`'s SX) as wts_point, in `parts(fn)` parts (`lanes.lane_parts`),
    grouped into units of about equal C, then in the last unit wts_point itself and tangent.c's loops. The
    same parts give the same doubles however many units they are compiled in."""
    units = UNITS if units is None else units
    head = f"#define WTS_NX {NX}\n#define WTS_NP {NP}\n#define WTS_NG {NG}\n#define WTS_L {L}\n" + lanes.prelude()
    main, bodies = lanes.lane_parts(fn, "wts_point", lane_in={2, 3}, lane_out={1, 3, 5}, parts=parts(fn))
    total, acc = sum(len(b) for b in bodies), 0
    groups: list[list[str]] = [[] for _ in range(max(1, min(units, len(bodies))))]
    for b in bodies:
        groups[min(len(groups) - 1, acc * len(groups) // max(total, 1))].append(b)
        acc += len(b)
    out = [head + "".join(g) for g in groups]
    out[-1] += main + "\n" + _LOOPS.read_text()
    return out


def parts(fn: ca.Function) -> int:
    """The parts of a lane function of `fn` (`lanes.lane_parts`): one per `PART_INSTRUCTIONS` instructions."""
    return max(1, -(-fn.n_instructions() // PART_INSTRUCTIONS))


def _compile(c_sources: list[str], name: str, tmp: Path) -> Path:
    """The library `name`.so in `tmp` from its units `c_sources`: their compilers run at once, then the link."""
    cc = toolchain.check_compiler().split()
    objs, procs = [], []
    for i, text in enumerate(c_sources):
        c, o = tmp / f"{name}_u{i}.c", tmp / f"{name}_u{i}.o"
        c.write_text(text)
        objs.append(o)
        procs.append(subprocess.Popen(cc + list(CFLAGS) + ["-c", str(c), "-o", str(o)], stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True))
    errs = [(proc.returncode, err) for proc in procs for _, err in [proc.communicate()]]
    out = tmp / f"{name}.so"
    if all(rc == 0 for rc, _ in errs):
        proc = subprocess.run(cc + list(CFLAGS) + ["-shared"] + [str(o) for o in objs] + ["-o", str(out), "-lm"],
                              capture_output=True, text=True, check=False)
        errs.append((proc.returncode, proc.stderr))
    for rc, err in errs:
        if rc != 0:
            raise CompilerError(f"compiling the tangent kernels {name} failed: {err.strip()[-300:]}", stderr=err)
    return out


def _build(so: Path, fn: Callable[[], ca.Function]) -> Path:
    return build_once(so, lambda tmp: _compile(source(fn()), so.stem, Path(tmp)))


def _open(so: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(so))
    sizes = (_INT * 4)()
    lib.wts_sizes(sizes)
    if tuple(sizes) != (NX, NP, NG, L):
        raise RuntimeError(f"{so}: compiled for sizes {tuple(sizes)}, expected {(NX, NP, NG, L)}")
    return lib


def ensure(items: Iterable[tuple[Path, Callable[[], ca.Function]]]) -> None:
    """Compile the missing lane libraries among items ((path, SX function builder)), JOBS at a time: the C is
    generated here (casadi, one thread), each library's compiler starts as soon as its C is written (the
    next one's C is generated meanwhile), the larger variants' first (`_larger_first`)."""
    todo = _larger_first([(so, fn) for so, fn in dict(items).items() if not valid(so)])
    if not todo:
        return
    with ThreadPoolExecutor(max_workers=JOBS) as pool:
        futures = [pool.submit(build_once, so, _compiler_of(source(fn()), so.stem)) for so, fn in todo]
        for fut in futures:
            fut.result()


#: the variants' lane functions, most operations first (a mode's: ideal 5 800, joints 9 900-13 600, qp1
#: 17 100-18 500): the longest compiles start first, so the last one to finish is a short one
_SIZE_ORDER = ("qp", "qp1", "slide", "joints", "ideal")


def _larger_first(todo: list) -> list:
    """items ((path, builder)) ordered by their variant's place in `_SIZE_ORDER` (the kind_variant_mode_key
    name of `library_path`; the others last, in their order)."""
    def rank(item) -> int:
        base = item[0].name.split("_")[1]
        return _SIZE_ORDER.index(base) if base in _SIZE_ORDER else len(_SIZE_ORDER)
    return sorted(todo, key=rank)


def _compiler_of(c_sources: list[str], name: str) -> Callable[[Path], Path]:
    """build_once's build step for the generated C `c_sources` (its units)."""
    def build(tmp: Path) -> Path:
        return _compile(c_sources, name, Path(tmp))
    return build


def _ptr(a: np.ndarray) -> int:
    """The address of a C-contiguous float64 array's data (what the C reads or writes as a double *); the
    caller keeps the array alive (a named local) until the call returns."""
    return a.ctypes.data


def _groups(ncol: int) -> list[slice]:
    return [slice(b, min(b + L, ncol)) for b in range(0, ncol, L)]


def _lanes(A: np.ndarray, cols: slice) -> np.ndarray:
    """Columns `cols` of A (rows, ncol) as a C-contiguous (rows, L) lane block, zero-padded."""
    out = np.zeros((A.shape[0], L))
    out[:, :cols.stop - cols.start] = A[:, cols]
    return out


class LaneKernels:
    """The lane kernels of one biped, variant and contact mode (module docstring): `so` their library
    (built by `ensure` or here from `point`, a builder of `point.point_function`'s SX)."""

    def __init__(self, so: Path, point: Callable[[], ca.Function]):
        lib = _open(_build(so, point))
        self._replay = lib.wts_replay
        self._replay.argtypes = [_DP, _DP, _INT, _DP, _DP, _DP, _DP]
        self._point = lib.wts_point_at
        self._point.argtypes = [_DP] * 8
        self._rate = lib.wts_rk4_rate
        self._rate.argtypes = [_DP, _DP, ctypes.c_double, _DP]
        self._powers = lib.wts_powers
        self._powers.argtypes = [_DP, _INT, _DP, _DP, _DP, _DP, _DP]
        self.so = so

    def replay(self, p, Xs: np.ndarray, H: np.ndarray, V: np.ndarray, W: np.ndarray,
               path: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """V (18, ncol) after the RK4 steps from the states Xs (n, 18) of lengths H (n,); with path also the
        tangent after every step (18, ncol, n). W (NP, ncol): the tangent of p (constant along the steps)."""
        Xs = np.ascontiguousarray(Xs, float)
        H = np.ascontiguousarray(H, float)
        p = np.ascontiguousarray(p, float)
        n, ncol = Xs.shape[0], V.shape[1]
        out = np.empty((NX, ncol))
        Vs = np.empty((NX, ncol, n)) if path else None
        px, ph, pp = _ptr(Xs), _ptr(H), _ptr(p)
        for cols in _groups(ncol):
            Vb, Wb = _lanes(V, cols), _lanes(W, cols)
            buf = np.empty((n, NX, L)) if path else None
            if self._replay(px, ph, n, pp, _ptr(Vb), _ptr(Wb), None if buf is None else _ptr(buf)):
                raise SimulationError("exact stride Jacobian: a tangent of the RK4 steps is not finite")
            w = cols.stop - cols.start
            out[:, cols] = Vb[:, :w]
            if Vs is not None and buf is not None:
                Vs[:, cols, :] = buf[:, :, :w].transpose(1, 2, 0)
        return out, Vs

    def event_tangent(self, x, p, V, W):
        """(f (18,), g (NG,), dF (18, n), dG (NG, n)) at x for the tangent columns V (18, n), W (NP, n)."""
        x = np.ascontiguousarray(x, float)
        p = np.ascontiguousarray(p, float)
        n = V.shape[1]
        f, g = np.empty(NX), np.empty(NG)
        dF, dG = np.empty((NX, n)), np.empty((NG, n))
        dFb, dGb = np.empty((NX, L)), np.empty((NG, L))  # each group's results (copied out below)
        fixed = (_ptr(x), _ptr(p), _ptr(f), _ptr(dFb), _ptr(g), _ptr(dGb))
        for cols in _groups(n):
            Vb, Wb = _lanes(V, cols), _lanes(W, cols)
            if self._point(fixed[0], fixed[1], _ptr(Vb), _ptr(Wb), *fixed[2:]):
                raise SimulationError("exact stride Jacobian: a tangent at an event is not finite")
            w = cols.stop - cols.start
            dF[:, cols], dG[:, cols] = dFb[:, :w], dGb[:, :w]
        return f, g, dF, dG

    def rk4_rate(self, x0, p, h: float) -> np.ndarray:
        """d/dh of the RK4 step x0 -> x0 + h/6 (k1 + 2 k2 + 2 k3 + k4) (18,), by the chain rule through its stages."""
        out = np.empty(NX)
        x0, p = np.ascontiguousarray(x0, float), np.ascontiguousarray(p, float)  # alive during the call
        if self._rate(_ptr(x0), _ptr(p), float(h), _ptr(out)):
            raise SimulationError("exact stride Jacobian: the rate of a located RK4 step is not finite")
        return out

    def powers(self, p, Xs: np.ndarray, Vs: np.ndarray, W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The positive joint power at the samples Xs (n, 18) of this mode and its tangents (n, ncol) for the
        sample tangents Vs (18, ncol, n)."""
        Xs = np.ascontiguousarray(Xs, float)
        p = np.ascontiguousarray(p, float)
        n, ncol = Xs.shape[0], Vs.shape[1]
        pw, dpw = np.empty(n), np.empty((n, ncol))
        for cols in _groups(ncol):
            w = cols.stop - cols.start
            Vb = np.zeros((n, NX, L))
            Vb[:, :, :w] = Vs[:, cols, :].transpose(2, 0, 1)
            Wb = _lanes(W, cols)
            db = np.empty((n, L))
            if self._powers(_ptr(Xs), n, _ptr(p), _ptr(Vb), _ptr(Wb), _ptr(pw), _ptr(db)):
                raise SimulationError("exact stride Jacobian: a tangent of the joint power is not finite")
            dpw[:, cols] = db[:, :w]
        return pw, dpw


def flags_of(p) -> np.ndarray:
    """The mode's flag entries of p (N_FLAGS,)."""
    return np.asarray(p, float)[FLAGS].copy()
