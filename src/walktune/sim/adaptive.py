"""The compiled driver: `driver.c`'s loop, called through ctypes.

Dormand-Prince 5(4) with error control (or, with `io.dt` > 0, fixed
classical RK4 steps: `SimOptions(integrator=Integrator.RK4)`) steps the
current mode's flow in C (no Python per step) and stops at a breakpoint, at
an event (located to 1e-11 s on the dense output, or on RK4 steps from the
step's start, by the one location routine of which
`walktune.sim.guards.locate` is the Python reference), when the sample
buffer is full, or on divergence. The integrated vector z (NZ,) is
the state x (18,) followed by the work integrals W (3,) (J; see
`walktune.plant.aux.work_rates`), so the costs of transport are exact
integrals, independent of where the samples fall.

A `Driver` is one library's driver, loaded once and shared; its scalars in
and out are the typed struct `DriverIO` (`walktune.codegen.driver_io`),
checked field by field against the library when it loads. A rollout calls
it through its own `Workspace` (`Driver.workspace()`: the C work buffers,
the io struct, dz/dt and the event buffer), so rollouts in several threads
do not share any buffer. ctypes releases the GIL during the call.
"""
from __future__ import annotations

import ctypes
from enum import IntEnum
from pathlib import Path

import numpy as np

from walktune.codegen.driver_io import DRIVER_IO, SIZES, DriverIO
from walktune.codegen.integrator import NZ
from walktune.plant.aux import NQ
from walktune.plant.layout import AUX, GUARDS, P

__all__ = ["NQ", "NZ", "Code", "Driver", "Workspace", "layout_problem"]

_INT = ctypes.c_longlong  # driver.c's wt_int
_NEV = NZ + GUARDS.size + AUX.size
_DP = ctypes.POINTER(ctypes.c_double)


class Code(IntEnum):
    """Why a call of the driver returned (driver.c's header)."""

    STOP = 0
    EVENT = 1
    FULL = 2
    DIVERGED = 3
    STEP_TOO_SMALL = 4
    KERNEL_FAILED = -1
    NO_FIXED_STEPS = -2  # fixed steps asked of a library without them (one specialized to a mode)


def layout_problem(lib: ctypes.CDLL, variant: str) -> str | None:
    """What differs between the library's compiled wt_io struct and sizes and
    this Python's (`DriverIO`, `SIZES`), field by field; None if nothing."""
    field = getattr(lib, f"wt_io_field_{variant}")
    field.restype = ctypes.c_char_p
    field.argtypes = [ctypes.c_int, ctypes.POINTER(_INT), ctypes.POINTER(_INT)]
    off, size = _INT(), _INT()
    field(-1, ctypes.byref(off), ctypes.byref(size))
    if size.value != ctypes.sizeof(DriverIO):
        return f"sizeof(wt_io) is {size.value} bytes, DriverIO has {ctypes.sizeof(DriverIO)}"
    for i, f in enumerate(DRIVER_IO):
        name = field(i, ctypes.byref(off), ctypes.byref(size))
        py = getattr(DriverIO, f.name)
        if name is None or name.decode() != f.name or (off.value, size.value) != (py.offset, py.size):
            got = "none" if name is None else f"{name.decode()} at {off.value} ({size.value} bytes)"
            return f"wt_io field {i}: {got}, DriverIO has {f.name} at {py.offset} ({py.size} bytes)"
    if field(len(DRIVER_IO), ctypes.byref(off), ctypes.byref(size)) is not None:
        return f"wt_io has more than the {len(DRIVER_IO)} fields of DriverIO"
    sizes = (_INT * len(SIZES))()
    getattr(lib, f"wt_sizes_{variant}")(sizes)
    if tuple(sizes) != tuple(SIZES.values()):
        return f"sizes {dict(zip(SIZES, sizes))}, expected {SIZES}"
    return None


def _rows_of(arr: np.ndarray, n: int, rows: int) -> ctypes.Array[ctypes.c_double]:
    """Rows n .. n + rows of the C-contiguous float64 sample buffer `arr` as one C double array."""
    block = arr[n:n + rows]
    return (ctypes.c_double * block.size).from_buffer(block)  # type: ignore[arg-type]  # (numpy arrays are buffers)


class Driver:
    """The driver of one variant's library `so` (`variant`: its C name), shared
    by the rollouts of a process; call it through a `Workspace`."""

    def __init__(self, so: Path, variant: str):
        self.lib = ctypes.CDLL(str(so))
        problem = layout_problem(self.lib, variant)
        if problem is not None:
            raise RuntimeError(f"{so}: the driver was compiled for another layout: {problem}")
        self.fn = getattr(self.lib, f"wt_drive_{variant}")
        self.fn.restype = ctypes.c_int
        # ws, io, z, kz, p, thr, armed, T, Z, AUXS, ev
        self.fn.argtypes = [ctypes.c_void_p, ctypes.POINTER(DriverIO)] + [_DP] * 9
        self._new = getattr(self.lib, f"wt_ws_new_{variant}")
        self._new.restype = ctypes.c_void_p
        self._new.argtypes = []
        self._free = getattr(self.lib, f"wt_ws_free_{variant}")
        self._free.restype = None
        self._free.argtypes = [ctypes.c_void_p]
        self.sampled_fn = getattr(self.lib, f"wt_drive_sampled_{variant}", None)  # the 'held' variant's
        if self.sampled_fn is not None:  # the arguments of fn, then samp
            self.sampled_fn.restype = ctypes.c_int
            self.sampled_fn.argtypes = [*self.fn.argtypes, _DP]

    def workspace(self) -> Workspace:
        """A new workspace of this driver (one rollout's; freed with it)."""
        return Workspace(self)


class Workspace:
    """One caller's workspace of a `Driver`: the C work buffers (wt_ws), the
    io struct (`io`, a `DriverIO`), dz/dt at z (kz) and the event buffer (ev:
    z, guards, aux at the event). One call at a time uses it.

    The arrays reach C as ctypes arrays of doubles over their memory
    (`from_buffer`: C-contiguous, writable and large enough, or an error),
    each made once per array object (the caller's z, p, thr and armed are
    the same objects between events)."""

    def __init__(self, driver: Driver):
        self.driver = driver
        ws = driver._new()
        if not ws:
            raise MemoryError("the compiled driver could not allocate its workspace")
        self._ws: ctypes.c_void_p | None = ctypes.c_void_p(ws)
        self.io = DriverIO()
        self._io = ctypes.pointer(self.io)
        self.kz = np.zeros(NZ)
        self.ev = np.zeros(_NEV)
        self._views: dict[str, tuple[np.ndarray, ctypes.Array[ctypes.c_double]]] = {}
        self._kz, self._ev = self._view("kz", self.kz, NZ), self._view("ev", self.ev, _NEV)

    def __del__(self) -> None:
        ws, self._ws = getattr(self, "_ws", None), None
        if ws:
            self.driver._free(ws)

    def _view(self, name: str, arr: np.ndarray, size: int) -> ctypes.Array[ctypes.c_double]:
        """The double[size] over the float64 vector `arr` (size,), made once per array object."""
        got = self._views.get(name)
        if got is not None and got[0] is arr:
            return got[1]
        if arr.dtype != np.float64 or arr.shape != (size,):
            raise ValueError(f"driver argument {name}: expected a float64 vector of shape ({size},), got "
                             f"{arr.dtype} {arr.shape}")
        view = (ctypes.c_double * size).from_buffer(arr)  # type: ignore[arg-type]  # (numpy arrays are buffers)
        self._views[name] = (arr, view)
        return view

    def run(self, z: np.ndarray, p: np.ndarray, thr: np.ndarray, armed: np.ndarray, T: np.ndarray,
            Z: np.ndarray, AUXS: np.ndarray, n: int) -> Code:
        """One call: z (NZ,) and armed (NG,) are updated in place; up to io.nmax
        samples go to rows n.. of T (N,), Z (N, NZ), AUXS (N, NAUX)
        (C-contiguous float64; ValueError for a shape or dtype that does not hold them)."""
        rows = self._rows(T, Z, AUXS, n)
        code = self.driver.fn(self._ws, self._io, self._view("z", z, NZ), self._kz, self._view("p", p, P.size),
                              self._view("thr", thr, GUARDS.size), self._view("armed", armed, GUARDS.size),
                              _rows_of(T, n, rows),
                              _rows_of(Z, n, rows),
                              _rows_of(AUXS, n, rows), self._ev)
        return Code(code)

    def _rows(self, T: np.ndarray, Z: np.ndarray, AUXS: np.ndarray, n: int) -> int:
        """io.nmax, once T (N,), Z (N, NZ), AUXS (N, NAUX) are checked to hold that many rows from row n."""
        k = self.io.nmax
        if (Z.shape[1:] != (NZ,) or AUXS.shape[1:] != (AUX.size,) or not 0 <= k <= T.shape[0] - n
                or Z.shape[0] != T.shape[0] or AUXS.shape[0] != T.shape[0]
                or not T.dtype == Z.dtype == AUXS.dtype == np.float64):
            raise ValueError(f"driver samples: T {T.dtype} {T.shape}, Z {Z.shape}, AUXS {AUXS.shape} from row {n} "
                             f"cannot hold {k} float64 rows of ({NZ},) and ({AUX.size},)")
        return int(k)

    def run_sampled(self, z: np.ndarray, p: np.ndarray, thr: np.ndarray, armed: np.ndarray, T: np.ndarray,
                    Z: np.ndarray, AUXS: np.ndarray, n: int, samp: np.ndarray) -> Code:
        """As `run`, with the sampled controller's state samp (`walktune.sim.sampled`): p's u_hold
        entries and samp are updated in place by the driver's loop over the sample instants."""
        if self.driver.sampled_fn is None:
            raise RuntimeError("this library has no sampled controller (only the 'held' variant's has)")
        rows = self._rows(T, Z, AUXS, n)
        code = self.driver.sampled_fn(self._ws, self._io, self._view("z", z, NZ), self._kz, self._view("p", p, P.size),
                                      self._view("thr", thr, GUARDS.size), self._view("armed", armed, GUARDS.size),
                                      _rows_of(T, n, rows),
                                      _rows_of(Z, n, rows),
                                      _rows_of(AUXS, n, rows), self._ev,
                                      self._view("samp", samp, samp.shape[0] if samp.ndim == 1 else -1))
        return Code(code)
