"""Benchmark: study throughput of `walktune tune`.

Runs a real study, a copy of studies/efficient_walking_cmaes.yaml (12
parameters, 5 scenarios of 10 s in `joints`, pycma CMA-ES) with a fresh
journal storage, for --trials trials (at least 100) with 1 and with 2
workers, and prints the trials per second, the projected time of a
1000-trial study, and the peak RSS of the largest process of the run (the
workers; targets: 1000 trials in at most 5 minutes with 2 workers, a
worker's peak RSS at most 400 MB).

    python bench/study.py [--trials 100] [--workers 1 2]

Timings on a shared machine are inflated by its load, printed beside them.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "efficient_walking_cmaes.yaml"


def _walktune() -> list[str]:
    exe = shutil.which("walktune")
    return [exe] if exe else [sys.executable, "-c", "import sys; from walktune.cli import main; sys.exit(main())"]


def _study_copy(folder: Path, trials: int, workers: int) -> Path:
    spec = yaml.safe_load(STUDY.read_text())
    spec["name"] = f"bench_efficient_walking_w{workers}"
    from walktune.config import resolve_gains_path

    spec["base_gains"] = str(resolve_gains_path(spec["base_gains"], option="base_gains", folder=STUDY.parent).resolve())
    spec["n_trials"] = trials
    path = folder / f"bench_w{workers}.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def run(trials: int, workers: int) -> tuple[float, float, float]:
    """(wall s, CPU s of all its processes, peak RSS MB of the largest
    process) of one study run, in a child process."""
    with tempfile.TemporaryDirectory(prefix="walktune-bench-study-") as tmp:
        folder = Path(tmp)
        study = _study_copy(folder, trials, workers)
        cmd = _walktune() + ["tune", str(study), "--n-trials", str(trials), "--workers", str(workers),
                             "--storage", str(folder / "journal.log"), "--no-progress"]
        # a child that runs the study and reports its descendants' peak RSS
        probe = ("import resource, subprocess, sys; r = subprocess.run(sys.argv[1:]); "
                 "u = resource.getrusage(resource.RUSAGE_CHILDREN); "
                 "print(u.ru_maxrss, u.ru_utime + u.ru_stime, r.returncode)")
        t0 = time.perf_counter()
        p = subprocess.run([sys.executable, "-c", probe] + cmd, capture_output=True, text=True, cwd=folder,
                           check=False)
        wall = time.perf_counter() - t0
        if p.returncode != 0 or not p.stdout.strip():
            raise SystemExit(f"the study failed: {p.stderr.strip()[-500:]}")
        rss_kb, cpu, code = p.stdout.strip().splitlines()[-1].split()
        if code != "0":
            raise SystemExit(f"walktune tune exited with {code}: {p.stderr.strip()[-500:]}")
        return wall, float(cpu), int(rss_kb) / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    if args.trials < 1:
        raise SystemExit("--trials: expected a positive number")
    print(f"study: a copy of {STUDY.relative_to(ROOT)} (5 scenarios of 10 s, joints), {args.trials} trials, "
          f"kernels already compiled")
    for w in args.workers:
        load = "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())
        wall, cpu, rss = run(args.trials, w)
        rate = args.trials / wall
        per = cpu / args.trials
        print(f"  {w} worker{'s' if w > 1 else ' '}: {wall:6.1f} s, {rate:5.2f} trials/s, "
              f"1000 trials in {1000 / rate / 60:5.1f} min (target 5 min with 2 workers); "
              f"{per:.2f} CPU s per trial (1000 trials on {w} free core{'s' if w > 1 else ''}: "
              f"{1000 * per / w / 60:4.1f} min); peak RSS of the largest process {rss:5.0f} MB "
              f"(target 400 MB); {load} at the start")


if __name__ == "__main__":
    main()
