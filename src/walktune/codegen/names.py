"""The names of the compiled libraries: one per kernel variant, biped,
walktune, compiler, flags, CPU and casadi (`library_path`), and one per
variant specialized to a contact mode (`special_name`); `foreign` tells
the names this machine would not build.
"""
from __future__ import annotations

import hashlib
import re
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import casadi as ca

from walktune.codegen.cache import cache_dir
from walktune.model.params import BipedParams
from walktune.codegen.toolchain import (CFLAGS, COMMON_FLAGS, DRIVER_SHA, KERNEL_VERSION, PLAIN_DRIVER_SHA,
                                        QUICK_FLAGS, SX_OPTS, compiler, cpu)
from walktune.plant.variant import VARIANTS, PlantVariant

__all__ = ["KINDS", "SLIP_LETTERS", "foreign", "library_path", "optimizer_library_path", "special_name"]

#: the functions of a variant's library, `wt_KIND_VARIANT` (`walktune.codegen.functions` builds them)
KINDS = ("eval", "step", "multi", "probe", "model", "fq", "dp")

#: casadi's version (its generated C differs between versions)
_CASADI: str = ca.__version__  # type: ignore[attr-defined]


#: the letters of a foot's slip sign -1, 0, +1 in `special_name`
SLIP_LETTERS = "n0p"


def special_name(variant: str, flags: Any, slip: Any = None) -> str:
    """The C name of a variant specialized to one mode's flags (20,): the
    variant and the bit masks act, slide, mon, fwd (e.g. 'joints_a19s0m63f3');
    a friction variant's also carries the mode's slip signs (2,: right,
    left; `SLIP_LETTERS`, e.g. 'joints_fric_a19s0m63f3_slipn0')."""
    f = [int(round(float(v))) for v in flags]
    bits = [sum(f[o + i] << i for i in range(n)) for o, n in ((0, 6), (6, 6), (12, 6), (18, 2))]
    name = "{}_a{}s{}m{}f{}".format(variant, *bits)
    if slip is not None:
        name += "_slip" + "".join(SLIP_LETTERS[int(round(float(v))) + 1] for v in slip)
    return name


def library_path(biped: Any, variant: str, flags: tuple[str, ...] | None = None, name: str | None = None) -> Path:
    """The cached library of `variant` (a `PlantVariant.name`) for `biped`, at
    `flags` (default: the variant's `CFLAGS`); name: a `special_name`."""
    joined = " ".join((CFLAGS[variant] if flags is None else flags) + COMMON_FLAGS)
    name = name or variant
    # the driver's pieces that library compiles (the sampled controller's in its own only: `PLAIN_DRIVER_SHA`)
    driver = DRIVER_SHA if PlantVariant.of_name(variant).sampled else PLAIN_DRIVER_SHA
    key = hashlib.sha1(f"{KERNEL_VERSION}|{name}|{biped.params!r}|{_CASADI}|{compiler()}|{joined}|"
                       f"{SX_OPTS}|{cpu()}|{driver}".encode()).hexdigest()[:16]
    return cache_dir() / f"{'special' if name != variant else 'kernels'}_{name}_{key}.so"


#: the optimiser's libraries' version (2: sealed libraries, `walktune.codegen.cache`)
OPT_VERSION = "2"


def optimizer_library_path(variant: str, functions: list[ca.Function], cc: str, flags: tuple[str, ...]) -> Path:
    """The cached library of the optimiser's `functions` of `variant`: keyed by
    their serialized expression graphs, casadi, the compiler and its flags."""
    digest = hashlib.sha1(f"{OPT_VERSION}|{_CASADI}|{cc}|{' '.join(flags)}".encode())
    for f in functions:
        digest.update(f.serialize().encode())
    return cache_dir() / f"optimize_{variant}_{digest.hexdigest()[:16]}.so"


def foreign(names: Any) -> set[str]:
    """The library names among `names` that this machine's walktune would
    not build for the default biped's variants and modes (another walktune,
    compiler, CPU, casadi, biped, or not a kernel library at all)."""
    biped = SimpleNamespace(params=BipedParams())  # the library names need only its parameters
    out = set()
    for name in names:
        m = re.fullmatch(r"special_(\w+?)_a(\d+)s(\d+)m(\d+)f(\d+)(?:_slip([n0p])([n0p]))?_[0-9a-f]{16}\.so", name)
        g = re.fullmatch(r"kernels_(\w+)_[0-9a-f]{16}\.so", name)
        if m and m.group(1) in VARIANTS and (m.group(6) is not None) == PlantVariant.of_name(m.group(1)).friction:
            bits = [int(m.group(i)) for i in range(2, 6)]
            flags = [float(b >> i & 1) for b, n in zip(bits, (6, 6, 6, 2)) for i in range(n)]
            slip = None if m.group(6) is None else [SLIP_LETTERS.index(m.group(i)) - 1.0 for i in (6, 7)]
            if library_path(biped, m.group(1), name=special_name(m.group(1), flags, slip)).name == name:
                continue
        elif g and g.group(1) in VARIANTS:
            v = g.group(1)
            if name in (library_path(biped, v).name, library_path(biped, v, QUICK_FLAGS).name):
                continue
        out.add(name)
    return out
