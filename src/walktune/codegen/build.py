"""Generate and compile the kernel libraries of the simulator.

`generate` writes the C of one variant's functions (`walktune.codegen.functions`,
generic or specialized to a mode); `compile_variants` compiles several at
once (the compilers in parallel; -O0 first for the `QUICK` ones, their
optimized libraries then in the background, `walktune.codegen.background`,
or later: `spawn_later`);
`compile_special` compiles one mode-specialized library (the background
compiler of `walktune.codegen.specialize`). Every library appears sealed
and atomically (`walktune.codegen.cache.seal`).
"""
from __future__ import annotations

import fcntl
import logging
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca

from walktune.codegen.background import building, sources, spawn, tell_background
from walktune.codegen.cache import cache_dir, seal, valid
from walktune.codegen.functions import kernel_functions, plant_of
from walktune.codegen.names import special_name
from walktune.codegen.driver_io import DRIVER_IO_HEADER
from walktune.codegen.toolchain import ABOUT_S, CFLAGS, COMMON_FLAGS, DRIVER_IO_H, QUICK_FLAGS, check_compiler
from walktune.errors import CompilerError
from walktune.plant.variant import PlantVariant

log = logging.getLogger(__name__)

__all__ = ["compile_functions", "compile_special", "compile_variants", "generate", "respawn", "spawn_later"]


def generate(biped: Any, variant: str, tmp: str, flags: Any = None, slip: Any = None) -> Path:
    """Write the C of `variant`'s library (a `PlantVariant.name`; specialized
    to the mode `flags` (20,) if given, and for a friction variant to its
    slip signs `slip` (2,)) and the driver's header (`DRIVER_IO_H`, from
    `walktune.codegen.driver_io`) into the folder `tmp`; the C's path."""
    name = variant if flags is None else special_name(variant, flags, slip)
    cg = ca.CodeGenerator(f"wt_{name}.c", {"with_header": False})
    for fn in kernel_functions(plant_of(biped), PlantVariant.of_name(variant), flags, slip):
        cg.add(fn)
    cg.generate(tmp + os.sep)
    (Path(tmp) / DRIVER_IO_H).write_text(DRIVER_IO_HEADER)
    return Path(tmp) / f"wt_{name}.c"


def compile_functions(functions: list[ca.Function], tmp: Path, c_name: str, so_name: str, cc: str,
                      flags: tuple[str, ...], *, what: str,
                      limit: Callable[[], float | None] | None = None) -> Path:
    """Generate C for `functions` as `c_name`.c and compile it into `so_name`
    in the folder `tmp` (no driver: the optimiser's flows); the library's
    path there. what: the library in words (for the error); limit: called
    when the C is written, just before the compiler starts (it may raise to
    stop there): the compiler's time limit, s, or None; the compiler is
    killed after it (subprocess.TimeoutExpired)."""
    cg = ca.CodeGenerator(f"{c_name}.c", {"with_header": False})
    for f in functions:
        cg.add(f)
    cg.generate(str(tmp) + os.sep)
    src, out = tmp / f"{c_name}.c", tmp / so_name
    cmd = cc.split() + list(flags) + [str(src), "-o", str(out), "-lm"]
    log.info("compiling %s", " ".join(cmd))
    timeout = limit() if limit is not None else None
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    if proc.returncode != 0:
        tail = " | ".join(line.strip() for line in proc.stderr.strip().splitlines()[-3:])
        raise CompilerError(f"compiling {what} failed ({cmd[0]} exit status "
                            f"{proc.returncode}): {tail or 'no output'}", stderr=proc.stderr)
    return out


def compile_special(biped: Any, variant: str, flags: Any, so: Path, slip: Any = None) -> None:
    """Generate and compile the library of `variant` specialized to a mode's
    flags (and a friction variant's to its slip signs `slip`) into `so`
    (atomically; at the variant's optimized flags). Called by the background
    process of `walktune.codegen.specialize`."""
    if valid(so):
        return
    tmp = Path(tempfile.mkdtemp(dir=so.parent, prefix="build-"))
    try:
        src = generate(biped, variant, str(tmp), flags, slip)
        out = tmp / so.name
        cmd = (check_compiler().split() + list(CFLAGS[variant] + COMMON_FLAGS)
               + sources(src, special_name(variant, flags, slip)) + ["-o", str(out), "-lm"])
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise CompilerError(f"compiling walktune's {special_name(variant, flags, slip)} kernels failed: "
                                f"{proc.stderr.strip()[-300:]}", stderr=proc.stderr)
        seal(out, so)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def respawn(biped: Any, variant: str, so: Path) -> None:
    """Generate `variant`'s C and start a background compiler of its
    optimized library `so` (the caller holds its lock)."""
    tmp = Path(tempfile.mkdtemp(dir=so.parent, prefix="build-"))
    try:
        src = generate(biped, variant, str(tmp))
        spawn(check_compiler(), src, variant, tmp, so, CFLAGS[variant])
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def compile_variants(biped: Any, jobs: dict[str, tuple[Path, tuple[str, ...]]],
                     background: dict[str, tuple[Path, tuple[str, ...]]] | None = None,
                     later: list[tuple[Any, ...]] | None = None) -> None:
    """Generate and compile the variants `jobs` (variant -> (library path,
    flags)), the C compilers running in parallel; each library appears
    atomically. background: variants whose optimized library (path, flags)
    is then compiled from the same C source by a detached compiler; with
    `later` (a list), not now: its `spawn` arguments are appended to it (the
    C kept in its folder) for `spawn_later`."""
    cc = check_compiler()
    background = background or {}
    t0 = time.perf_counter()
    about = max(3 if jobs[v][1] == QUICK_FLAGS else ABOUT_S[v] for v in jobs) + 2 * len(jobs)
    print(f"compiling walktune's kernels once for this machine (about {about} s; cached in {cache_dir()})",
          file=sys.stderr, flush=True)
    tmps: list[Path] = []
    procs: list[tuple[str, Path, Path, list[str], subprocess.Popen[str]]] = []
    try:
        for variant, (so, flags) in jobs.items():
            so.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(dir=so.parent, prefix="build-"))
            tmps.append(tmp)
            src = generate(biped, variant, str(tmp))
            tmp_so = tmp / so.name
            cmd = cc.split() + list(flags + COMMON_FLAGS) + sources(src, variant) + ["-o", str(tmp_so), "-lm"]
            log.info("compiling %s", " ".join(cmd))
            print(f"  {variant}: C generated ({time.perf_counter() - t0:.1f} s), compiling"
                  f"{' (-O0 first)' if variant in background else ''}", file=sys.stderr, flush=True)
            procs.append((variant, so, tmp_so, cmd, subprocess.Popen(cmd, stdout=subprocess.PIPE,
                                                                     stderr=subprocess.PIPE, text=True)))
        for variant, so, tmp_so, cmd, proc in procs:
            _, err = proc.communicate()
            if proc.returncode != 0:
                tail = " | ".join(line.strip() for line in err.strip().splitlines()[-3:])
                raise CompilerError(f"compiling walktune's {variant} kernels failed ({cmd[0]} exit status "
                                    f"{proc.returncode}): {tail or 'no output'}", stderr=err)
            seal(tmp_so, so)  # atomic: concurrent workers never see half a file
            print(f"  {variant}: compiled ({time.perf_counter() - t0:.1f} s)", file=sys.stderr, flush=True)
        for (variant, _, _, cmd, _), tmp in zip(procs, list(tmps)):
            if variant in background:
                args = (cc, tmp / f"wt_{variant}.c", variant, tmp, *background[variant])
                if later is None:
                    spawn(*args)
                else:
                    later.append(args)
                tmps.remove(tmp)  # the background compiler removes it (or spawn_later's caller)
    finally:
        for _, _, _, _, proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        for tmp in tmps:
            shutil.rmtree(tmp, ignore_errors=True)
    print(f"walktune's kernels compiled in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    if background and later is None:
        tell_background(f"optimized {', '.join(background)} kernels")


def spawn_later(items: list[tuple[Any, ...]]) -> None:
    """Start the background compilers that `compile_variants` put in `later` (`spawn`'s arguments), each unless
    its library is there or another process builds it (then its C's folder is removed)."""
    started = []
    for cc, src, variant, tmp, so, flags in items:
        with open(so.with_suffix(".lock"), "w") as lock:
            try:
                fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
                free = not (valid(so) or building(so))
            except OSError:
                free = False
            if free:
                spawn(cc, src, variant, tmp, so, flags)
                started.append(variant)
            else:
                shutil.rmtree(tmp, ignore_errors=True)
    if started:
        tell_background(f"optimized {', '.join(started)} kernels")
