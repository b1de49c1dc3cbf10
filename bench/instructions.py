"""Benchmark: the instructions (callgrind) one 10 s rollout executes, by part, on flat and on rough ground.

CPU time on this project's shared machine moves by 10-20 % with its load;
instruction counts do not. Each run is the rollout of `bench/terrain.py`
(tuned_efficient in `joints` from fig4, 10 s): flat ground with infinite
friction, rough ground (rough:sigma=S,corr=L,seed=N) with infinite friction
and with Coulomb friction mu. Each runs in its own process under
`valgrind --tool=callgrind`, after two warm-up rollouts (kernels loaded,
caches filled), with collection on only inside the measured rollout (it
runs inside functools.reduce: `--toggle-collect=functools_reduce`). The
parts (inclusive counts of the compiled functions): the driver (wt_dp_*),
the eval kernels of the mode selections and geometry (wt_eval_*), LAPACK's
least squares of the impacts (dgelsd), and the rest (Python, numpy and
everything else). Prints each run's counts and the ratio to the flat run.

    python bench/instructions.py [--runs flat,rough_inf,rough] [--sigma 0.01] [--corr 0.2] [--seed 2] [--friction 0.8]

Needs valgrind; each run takes a few minutes (most of it the imports under
valgrind). The callgrind files go to results/instructions/.
"""
from __future__ import annotations

import argparse
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "results" / "instructions"
#: the parts: label, and the test of a function's name (callgrind_annotate's, without its file)
_PARTS = (("driver", lambda fn: fn.startswith("wt_dp_")), ("eval kernels", lambda fn: fn.startswith("wt_eval_")),
          ("dgelsd", lambda fn: fn.endswith("dgelsd_64_") or fn == "dgelsd_"))


def _region(run: str, spec: str, mu: float) -> None:
    """In the measured process: two warm-ups, then the rollout inside functools.reduce."""
    import functools

    import walktune as wt
    from walktune.ground import parse_terrain

    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path("tuned_efficient"))
    q0 = wt.initial_state("fig4", biped)
    terrain = parse_terrain(spec)

    def rollout():
        return wt.simulate(biped, gains, q0, duration=10.0, actuation="joints", terrain=terrain, friction=mu)

    rollout()
    rollout()
    res = functools.reduce(lambda a, b: rollout(), [0, 1])
    print(f"{run}: {res.status}, {res.metrics.events} events")


def _parts(path: Path) -> tuple[int, dict[str, int]]:
    """(total, the parts' inclusive counts) of a callgrind file."""
    out = subprocess.run(["callgrind_annotate", "--inclusive=yes", "--threshold=100", str(path)],
                         capture_output=True, text=True, check=True).stdout
    total, parts = 0, {label: 0 for label, _ in _PARTS}
    for line in out.splitlines():
        m = re.match(r"\s*([\d,]+) \([^)]*\)\s+(\S+)", line)
        if not m:
            continue
        n, name = int(m.group(1).replace(",", "")), m.group(2)
        if name == "PROGRAM":
            total = n
            continue
        fn = name.rsplit(":", 1)[-1]
        if "'" in fn:  # (a recursion level: counted at its outer level)
            continue
        for label, match in _PARTS:
            if match(fn):
                parts[label] += n
    return total, parts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default="flat,rough_inf,rough", help="which runs (comma-separated: flat, rough_inf, rough)")
    ap.add_argument("--sigma", type=float, default=0.01)
    ap.add_argument("--corr", type=float, default=0.2)
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--friction", type=float, default=0.8, help="mu of the rough run (default 0.8)")
    ap.add_argument("--region", help=argparse.SUPPRESS)  # (internal: the measured process)
    args = ap.parse_args()
    rough = f"rough:sigma={args.sigma:g},corr={args.corr:g},seed={args.seed}"
    specs = {"flat": ("flat", math.inf), "rough_inf": (rough, math.inf), "rough": (rough, args.friction)}
    if args.region:
        _region(args.region, *specs[args.region])
        return
    if shutil.which("valgrind") is None or shutil.which("callgrind_annotate") is None:
        sys.exit("bench/instructions.py: needs valgrind and callgrind_annotate on PATH")
    runs = [r.strip() for r in args.runs.split(",") if r.strip()]
    bad = [r for r in runs if r not in specs]
    if bad:
        sys.exit(f"bench/instructions.py: --runs {','.join(bad)}: expected some of {', '.join(specs)}")
    OUT.mkdir(parents=True, exist_ok=True)
    python = os.path.realpath(sys.executable)  # (valgrind must start the interpreter itself, not a shim script)
    base = None
    for run in runs:
        path = OUT / f"{run}.callgrind"
        cmd = ["valgrind", "--tool=callgrind", "--collect-atstart=no", "--toggle-collect=functools_reduce",
               f"--callgrind-out-file={path}", python, __file__, "--region", run,
               f"--sigma={args.sigma}", f"--corr={args.corr}", f"--seed={args.seed}", f"--friction={args.friction}"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            sys.exit(f"bench/instructions.py: the {run} run failed: {proc.stderr.strip().splitlines()[-1:]}")
        total, parts = _parts(path)
        base = total if run == "flat" else base
        spec, mu = specs[run]
        label = spec + (f" mu {mu:g}" if math.isfinite(mu) else "")
        ratio = f"; {total / base:.2f}x flat" if base and run != "flat" else ""
        print(f"{label:36s} {total / 1e6:7.1f} M instructions: "
              + ", ".join(f"{k} {v / 1e6:.1f} M" for k, v in parts.items())
              + f", the rest {(total - sum(parts.values())) / 1e6:.1f} M{ratio}")


if __name__ == "__main__":
    main()
