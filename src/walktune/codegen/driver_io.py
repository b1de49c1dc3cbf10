"""The compiled driver's input/output struct, declared once (`DRIVER_IO`).

`driver.c` (Dormand-Prince with error control, or fixed RK4 steps, with
event location) takes its scalars in and
out of one call as a C struct `wt_io`. Its fields are declared here by
name, C type, unit and doc; from that one declaration come

- the C header `wt_driver_io.h` (`header`: the struct, the sizes of the
  vectors the driver reads and writes, and a table of each field's name,
  offset and size), written next to the generated kernels at code
  generation time and included by `driver.c`;
- the Python side's `ctypes.Structure` (`DriverIO`), with the same named,
  typed fields. `walktune.sim.adaptive` checks it field by field against the
  compiled library (`wt_io_field_<variant>`: the C compiler's offsets and
  sizes) before the first call.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass

from walktune.codegen.integrator import NZ
from walktune.plant.aux import NQ
from walktune.plant.layout import AUX, GUARDS, NX, P

__all__ = ["CTYPES", "DRIVER_IO", "DRIVER_IO_HEADER", "NSTAGE", "SIZES", "DriverIO", "Field", "header"]

#: stages of the Dormand-Prince step (FSAL: the 7th is the next step's first)
NSTAGE = 7

#: the C types a field may have, and their ctypes
CTYPES: dict[str, type] = {"double": ctypes.c_double, "int": ctypes.c_int}


@dataclass(frozen=True)
class Field:
    """One field of the driver's struct: name, C type ('double' or 'int'), unit, doc."""

    name: str
    ctype: str
    unit: str
    doc: str

    def __post_init__(self) -> None:
        if self.ctype not in CTYPES:
            raise ValueError(f"driver io field {self.name}: C type {self.ctype!r}, expected one of {', '.join(CTYPES)}")
        if not self.name.isidentifier():
            raise ValueError(f"driver io field {self.name!r}: not a C identifier")


#: The scalars in and out of one call of wt_drive_<variant> (`driver.c`).
DRIVER_IO: tuple[Field, ...] = (
    Field("t", "double", "s", "in: time of z; out: time reached"),
    Field("h", "double", "s", "in: the step size to try; out: the next one"),
    Field("t_stop", "double", "s", "stop time of this call (a breakpoint or the end)"),
    Field("rtol", "double", "1", "relative tolerance of the error norm"),
    Field("atol", "double", "rad, m", "absolute tolerance of the error norm on q"),
    Field("hmax", "double", "s", "largest step"),
    Field("hmin", "double", "s", "a step below this ends the call (code 4)"),
    Field("vmax", "double", "m/s or rad/s", "a rate above this is divergence (code 3)"),
    Field("nmax", "int", "1", "room in the sample buffers"),
    Field("fresh", "int", "1", "1: compute dz/dt at z first (p or z changed); 0: kz holds it (FSAL)"),
    Field("record_start", "int", "1", "1: record z itself as the first sample"),
    Field("entry_inconsistent", "int", "1", "1: the mode was entered without a consistent choice"),
    Field("inconsistent_time", "double", "s", "in/out: time spent with only disarmed guards violated after "
                                              "such an entry"),
    Field("n", "int", "1", "out: samples written"),
    Field("act", "int", "1", "held set of the mode (bit mask, CONSTRAINTS order): which gap guards are arrivals"),
    Field("t_event", "double", "s", "out (code 1): the located event time"),
    Field("fired", "int", "1", "out (code 1): the guard that fired (GUARDS index)"),
    Field("accepted", "int", "1", "in/out: accepted steps, counted"),
    Field("rejected", "int", "1", "in/out: rejected steps, counted"),
    Field("evals", "int", "1", "in/out: evaluations of the flow, counted"),
    Field("wtol", "double", "J", "absolute tolerance of the work integrals in the error norm (0: not in it)"),
    Field("atol_rate", "double", "rad/s, m/s", "absolute tolerance of the error norm on qdot"),
    Field("tau", "double", "s", "out (code 1): the located event's time into its step (t_event - tau: the step's "
                                "start)"),
    # fixed steps (the generic libraries' classical RK4, driver.c's drive_fixed)
    Field("dt", "double", "s", "fixed RK4 steps of dt (cut at t_stop); 0: Dormand-Prince with error control"),
    Field("multi", "int", "1", "fixed steps: runs of this many whole steps of dt where every guard is armed and the "
                               "run ends by t_stop (0: none)"),
    Field("has_prev", "int", "1", "in/out (fixed steps): 1: the workspace holds the last step's start state; 0 "
                                  "after an event (the caller sets 0 at a rollout's start)"),
    Field("t_prev", "double", "s", "in/out (fixed steps): the last step's start time"),
    Field("h_prev", "double", "s", "in/out (fixed steps): the last step's length"),
)

#: The sizes the driver is compiled for (the header's WT_<NAME>): the state
#: x, the work integrals, z, the stages, the guards, aux and p.
SIZES: dict[str, int] = {"NX": NX, "NQ": NQ, "NZ": NZ, "NSTAGE": NSTAGE, "NG": GUARDS.size, "NAUX": AUX.size,
                         "NP": P.size}


class DriverIO(ctypes.Structure):
    """The driver's `wt_io` struct (`DRIVER_IO`, in its order): `io.t`, `io.nmax`, ..."""

    _fields_ = [(f.name, CTYPES[f.ctype]) for f in DRIVER_IO]


def header(fields: tuple[Field, ...] = DRIVER_IO) -> str:
    """The C header `wt_driver_io.h` of `fields` (`DRIVER_IO`) and `SIZES`."""
    lines = ["/* generated by walktune.codegen.driver_io from DRIVER_IO: do not edit */",
             "#ifndef WT_DRIVER_IO_H", "#define WT_DRIVER_IO_H", "#include <stddef.h>", ""]
    lines += [f"#define WT_{k} {v}" for k, v in SIZES.items()]
    lines += ["", "/* the scalars in and out of one call of the driver */", "typedef struct {"]
    lines += [f"    {f.ctype} {f.name}; /* {f.unit}: {f.doc.replace('*/', '* /')} */" for f in fields]
    lines += ["} wt_io;", "", "/* each field's name, offset and size (checked by walktune.sim.adaptive) */",
              "typedef struct { const char *name; size_t offset, size; } wt_io_field_info;",
              f"#define WT_IO_NFIELDS {len(fields)}",
              "static const wt_io_field_info WT_IO_FIELDS[WT_IO_NFIELDS] = {"]
    lines += [f'    {{"{f.name}", offsetof(wt_io, {f.name}), sizeof(((wt_io *)0)->{f.name})}},' for f in fields]
    lines += ["};", "", "#endif", ""]
    return "\n".join(lines)


#: the header's text (part of every simulator library's name, with driver.c)
DRIVER_IO_HEADER = header()
