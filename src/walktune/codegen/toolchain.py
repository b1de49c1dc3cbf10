"""The C toolchain of the compiled kernels: compiler, flags, machine.

The compiler is $CC, else gcc (`check_compiler`: a one-line error without
one); the flags per kernel variant (`CFLAGS`; `QUICK` variants compile at
`QUICK_FLAGS` first) and the optimiser's (`OPT_CFLAGS`); the machine's CPU
(`cpu`: -march=native code runs only there) and the hand-written adaptive
driver compiled into every simulator library (`DRIVER_C`, with the pieces it
includes: `DRIVER_SOURCES`, hashed into the names of the libraries that compile
them: `DRIVER_SHA` for the sampled controller's, `PLAIN_DRIVER_SHA` without its
`HELD_PIECES` for the others).
"""
from __future__ import annotations

import functools
import hashlib
import json
import os
import platform
import re
import shutil
from pathlib import Path
from dataclasses import replace

from walktune.codegen.cache import PROCESSOR_FILE, cache_dir, private_dir, write_json
from walktune.codegen.driver_io import DRIVER_IO_HEADER
from walktune.errors import NoCompilerError, WalktuneError
from walktune.plant.variant import VARIANTS, PlantVariant

__all__ = ["ABOUT_S", "CFLAGS", "COMMON_FLAGS", "DRIVER_C", "DRIVER_IO_H", "DRIVER_SHA", "DRIVER_SOURCES", "HELD_PIECES",
           "KERNEL_VERSION", "OPT_CFLAGS", "PLAIN_DRIVER_SHA", "QUICK", "QUICK_FLAGS", "SX_OPTS",
           "check_compiler", "compiler", "cpu", "driver_sha", "driver_sources", "processor", "specialize"]

KERNEL_VERSION = "30"  # 30: the torso's fall guard on a profile is its height above the ground below it, not the gap scaled by r (walktune.plant.terrain); 29: Coulomb friction (P's mu and slip, GUARDS' stick and slip, AUX's slip .. a_t; the _fric variants, walktune.plant.friction); 28: the terrain (22-23: the ground variants, walktune.plant.terrain) and a robot's actuators (24-27: P's u_max .. u_hold, read by the _act and held variants; u_cut and loss in aux) together; 21: libraries sealed (walktune.codegen.cache); older unsealed ones are never looked at
#: options of the SX stage functions (common subexpressions eliminated)
SX_OPTS: dict[str, bool] = {"cse": True}
#: C compiler flags per variant (the large `joints` family compiles much
#: faster at -O1 for nearly the same speed; see bench/rollout.py)
#: the machine's instruction set (FMA, AVX2), no value-changing optimization
_NATIVE = ("-march=native", "-fno-trapping-math", "-fno-signed-zeros")
#: plus -ffast-math's reassociation and reciprocals, without its finite-math
#: assumption (NaN checks stay) and without crtfastmath.o (which would switch
#: the whole process to flush-to-zero when the library loads). Not for
#: `ideal`: there the energy test of the flight phase (tests/test_dynamics.py)
#: sees RK4's fourth order down to round-off, which reassociation blurs.
_FAST = _NATIVE + ("-fassociative-math", "-freciprocal-math")
#: `qp` (two or more sliding constraints: rare) at -O0: it compiles in a few
#: seconds instead of about a minute, and runs about 4x slower when used.
#: (the model-error variants of the joints family: their base variant's)
_BASE_CFLAGS = {"held": ("-O2",) + _FAST, "ideal": ("-O2",) + _NATIVE, "ideal_err": ("-O1",) + _FAST, "joints": ("-O2",) + _FAST,
                "slide": ("-O1",) + _FAST, "qp": ("-O0",), "qp1": ("-O1",) + _FAST}


def _line(name: str) -> str:
    """The straight-line twin of a variant (a ground variant compiles with its twin's flags)."""
    return replace(PlantVariant.of_name(name), ground=False, friction=False).name


CFLAGS = {name: _BASE_CFLAGS.get(_line(name)) or _BASE_CFLAGS[PlantVariant.of_name(name).base] for name in VARIANTS}
COMMON_FLAGS = ("-fPIC", "-shared", "-fno-math-errno")
#: rough compile time per variant on this project's 2-core machine, s (for the notice)
#: (the model-error variants of the joints family: 5 s more than their base variant)
_BASE_ABOUT_S = {"held": 10, "ideal": 8, "ideal_err": 12, "joints": 12, "slide": 25, "qp": 5, "qp1": 15}
ABOUT_S = {name: (_BASE_ABOUT_S.get(_line(name)) or _BASE_ABOUT_S[PlantVariant.of_name(name).base] + 5)
           + (10 if PlantVariant.of_name(name).ground else 0) for name in VARIANTS}
#: variants whose optimized library takes long to compile: on a new machine
#: they are first compiled at -O0 (seconds) and used at once, while the
#: optimized library compiles in a detached background process; processes
#: that start after it appears load it (`Kernels.refresh` for running ones)
QUICK = frozenset(name for name in VARIANTS
                  if _line(name) in {"ideal", "ideal_err", "joints", "slide", "qp1", "joints_err", "slide_err", "qp1_err"}
                  | {f"{v}_act{e}" for v in ("joints", "slide", "qp1") for e in ("", "_err")})
QUICK_FLAGS = ("-O0",)
#: the optimiser's flows (`walktune.optimize._compiled`): large C (ideal 6 MB,
#: joints 9 MB, qp 21 MB), compiled once at -O1 (a few minutes each; qp 471 s
#: at load 4). qp at -O0 compiled faster, but its Jacobian ran 5x slower
#: (2.7 against 0.55 ms per node), and a joints stride has 416 of its 790
#: nodes in qp phases: the constraint Jacobian took 7.8 s instead of 1.7 s
_OPT_COMMON = ("-march=native", "-fPIC", "-shared", "-fno-math-errno")
OPT_CFLAGS = {"ideal": ("-O1",) + _OPT_COMMON, "joints": ("-O1",) + _OPT_COMMON, "qp": ("-O1",) + _OPT_COMMON}
OPT_FALLBACK_FLAGS = ("-O0",) + _OPT_COMMON

#: the hand-written adaptive driver compiled into every variant's library,
#: and the name of its generated header (`walktune.codegen.driver_io`)
DRIVER_C = Path(__file__).with_name("driver.c")
DRIVER_IO_H = "wt_driver_io.h"
_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*"([^"]+)"', re.MULTILINE)


def driver_sources(driver: Path = DRIVER_C) -> tuple[Path, ...]:
    """`driver` and every piece it #includes "..." from its own folder (the
    pieces' own includes too), in the order the compiler reads them: the C of
    the driver's one translation unit. The generated header (`DRIVER_IO_H`,
    written beside the kernels' C) is not in that folder, nor listed."""
    out: list[Path] = []

    def visit(path: Path) -> None:
        if path in out:
            return
        out.append(path)
        for name in _INCLUDE.findall(path.read_text()):
            if (path.parent / name).is_file():
                visit(path.parent / name)

    visit(driver)
    return tuple(out)


#: the pieces only the sampled controller's libraries compile (the 'held' variant's, -DWT_HELD: the whole
#: piece is inside #ifdef WT_HELD): part of those libraries' names only, so a change there renames no other
HELD_PIECES = frozenset({"driver_sampled.c", "driver_hold.c"})


def driver_sha(driver: Path = DRIVER_C, header: str = DRIVER_IO_HEADER, *, held: bool = True) -> str:
    """The hash of the driver's C (each of `driver_sources(driver)` by its
    name and bytes; without `HELD_PIECES` unless `held`) and of the
    generated header's text `header`: a change in any of them changes the
    name of every simulator library that compiles it (`walktune.codegen.names`:
    the held pieces, the sampled controller's libraries only)."""
    h = hashlib.sha1()
    for path in driver_sources(driver):
        if path.name in HELD_PIECES and not held:
            continue
        data = path.read_bytes()
        h.update(f"{path.name}:{len(data)}:".encode() + data)
    h.update(header.encode())
    return h.hexdigest()[:12]


#: the files of the driver's C (`driver_sources`; shipped as package data)
DRIVER_SOURCES = driver_sources()
#: the driver's sources and its header's: part of the sampled controller's ('held') libraries' names
DRIVER_SHA = driver_sha()
#: the same without `HELD_PIECES`: part of every other simulator library's name
PLAIN_DRIVER_SHA = driver_sha(held=False)


def compiler() -> str:
    """The C compiler's command: $CC, else gcc."""
    return os.environ.get("CC") or "gcc"


def specialize() -> bool:
    """Whether to compile kernels specialized to each contact mode a rollout
    visits, in the background, and use them once there: WALKTUNE_SPECIALIZE=0
    says never (read where it is used, so a changed environment is heard)."""
    return os.environ.get("WALKTUNE_SPECIALIZE", "1") != "0"


@functools.lru_cache(maxsize=1)
def cpu() -> str:
    """The machine's CPU (model and feature flags): -march=native code runs
    only there. Read once per process (every library's name needs it)."""
    info = ""
    try:
        with open("/proc/cpuinfo") as fh:
            lines = fh.read().splitlines()
        info = "|".join(next((ln for ln in lines if ln.startswith(k)), "") for k in ("model name", "flags"))
    except OSError:
        pass
    return f"{platform.machine()}|{processor(info)}|{info}"


def processor(info: str) -> str:
    """`platform.processor()`, remembered in the cache folder (PROCESSOR_FILE) for this host, kernel and CPU
    `info`: on Linux it runs `uname -p` as a process of its own, which costs a warm run's start-up more than
    loading its libraries; any change of host name, kernel, machine or CPU asks `uname -p` again."""
    key = "|".join(os.uname()) + "|" + hashlib.sha256(info.encode()).hexdigest()
    path = cache_dir() / PROCESSOR_FILE
    try:
        data = json.loads(path.read_text())
        known = data.get("processor") if isinstance(data, dict) and data.get("key") == key else None
        if isinstance(known, str):
            return known
    except (OSError, ValueError):
        pass
    value = platform.processor()
    try:
        write_json(private_dir() / PROCESSOR_FILE, {"key": key, "processor": value})
    except (OSError, WalktuneError):  # an unsafe or unwritable cache: asked again next time (ensure() says why)
        pass
    return value


def check_compiler() -> str:
    """The compiler's command; NoCompilerError (one line: what to do) when it is not on PATH."""
    cc = compiler()
    if shutil.which(cc.split()[0]) is None:
        raise NoCompilerError(f"no C compiler found ({cc!r} is not on PATH): walktune compiles its kernels once per "
                            "machine; install one (apt-get install gcc) or name one with CC=...")
    return cc
