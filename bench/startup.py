"""Benchmark: the start-up of `walktune simulate --json` as a whole process.

Prints, in one run:
- the whole-process wall and CPU time (min and median of --repeat runs
  after one warm-up) of the default `walktune simulate --json` (the speed
  library's v0.81 from fig4, 10 s in `joints`) on a warm kernel cache
  (target: at most 0.6 s wall);
- the same for `python -c pass` and `walktune --help`, the floor under it;
- the import time of that run (`python -X importtime`: the top-level
  imports' cumulative time, the median over the runs) and its --top largest
  imports, with their cumulative times;
- which of the modules the run path should not need were imported anyway
  (scipy's solvers, the code generator's compiler and process tools).

    python bench/startup.py [--repeat 10] [--top 15]

The command is run as the console script runs it (`from walktune.cli import
main`) with this interpreter and PYTHONPATH, so it times the checkout it is
run from. Timings on a shared machine are inflated by its load, printed
beside them.
"""
from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import time
from _timing import load_average

#: the console script `walktune`, as its entry point runs it
SCRIPT = "import sys; from walktune.cli import main; sys.exit(main(sys.argv[1:]))"
#: seconds: the whole-process target of a 10 s `walktune simulate --json`
TARGET = 0.6
#: module prefixes the default run should not import (they are loaded when needed)
UNNEEDED = ("scipy.optimize", "scipy.linalg", "scipy.sparse", "optuna", "matplotlib", "subprocess", "shlex",
            "platform", "sqlalchemy")


def _run(argv: list[str]) -> tuple[float, float, str, str]:
    """One whole process: (wall s, CPU s of the child, stdout, stderr)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} exited {proc.returncode}: {proc.stderr.strip()[-500:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, proc.stdout, proc.stderr


def _times(argv: list[str], repeat: int) -> tuple[list[float], list[float]]:
    _run(argv)  # warm-up: the page cache, and the kernel cache if it was cold
    walls, cpus = [], []
    for _ in range(repeat):
        wall, cpu, _, _ = _run(argv)
        walls.append(wall)
        cpus.append(cpu)
    return walls, cpus


def _importtime(stderr: str) -> tuple[float, list[tuple[float, str]], list[str]]:
    """-X importtime's report -> (top-level total s, [(cumulative s, module)], every module imported)."""
    total, rows, names = 0.0, [], []
    for line in stderr.splitlines():
        if not line.startswith("import time:") or "|" not in line or "cumulative" in line:
            continue
        _, cumulative, name = line.split("|", 2)
        depth = (len(name) - len(name.lstrip())) // 2  # one leading blank, then two per level
        seconds = int(cumulative) * 1e-6
        names.append(name.strip())
        rows.append((seconds, name.rstrip()))
        if depth == 0:
            total += seconds
    return total, rows, names


def _row(label: str, walls: list[float], cpus: list[float]) -> str:
    return (f"{label:<34} wall min {min(walls):.3f} s, median {statistics.median(walls):.3f} s;"
            f" CPU median {statistics.median(cpus):.3f} s")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=10, help="counted runs of each command (default: 10)")
    parser.add_argument("--top", type=int, default=15, help="largest imports to list (default: 15)")
    args = parser.parse_args(argv)
    py = sys.executable
    simulate = [py, "-c", SCRIPT, "simulate", "--json"]
    print(f"walktune simulate --json as a whole process, {args.repeat} runs after a warm-up ({load_average()})")
    rows = [("python -c pass", [py, "-c", "pass"]), ("walktune --help", [py, "-c", SCRIPT, "--help"]),
            ("walktune simulate --json", simulate)]
    medians = {}
    for label, cmd in rows:
        walls, cpus = _times(cmd, args.repeat)
        medians[label] = statistics.median(walls)
        print(_row(label, walls, cpus))
    verdict = "meets" if medians["walktune simulate --json"] <= TARGET else "misses"
    print(f"target: at most {TARGET} s wall (median): {verdict} it")
    totals, last = [], None
    for _ in range(max(3, args.repeat // 2)):
        _, _, _, err = _run([py, "-X", "importtime", "-c", SCRIPT, "simulate", "--json"])
        last = _importtime(err)
        totals.append(last[0])
    assert last is not None
    total, imports, names = last
    print(f"import time (python -X importtime, top-level cumulative): median {statistics.median(totals):.3f} s"
          f" of {len(names)} modules")
    for seconds, name in sorted(imports, reverse=True)[:args.top]:
        print(f"  {seconds * 1e3:7.1f} ms {name}")
    loaded = sorted({p for n in names for p in UNNEEDED if n == p or n.startswith(p + ".")})
    print("imported though the run does not need them:", ", ".join(loaded) if loaded else "none")
    return 0


if __name__ == "__main__":
    sys.exit(main())
