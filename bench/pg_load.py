"""Load check (not CI): 4 worker processes on one PostgreSQL study of 200 fast trials.

Starts a throw-away PostgreSQL (walktune.testing.postgres), then 4
`walktune tune` processes at the same moment on one empty database
(the fake rollout, `walktune.testing.cli`: microseconds per trial, so the
wall time is the storage's). Prints every process's exit status, the trial
counts (COMPLETE must be 200, numbers unique, none RUNNING or FAIL), and the
storage overhead per trial: the workers' total wall time divided by the
trials, against the same study on a journal file with 1 worker.

    python bench/pg_load.py [--workers 4] [--n-trials 200]
"""
from __future__ import annotations

import argparse
import collections
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

CLI = "import sys; from walktune.testing.cli import main; sys.exit(main(sys.argv[1:]))"  # on the fake rollout


def _run_all(cmds: list[list[str]], env: dict) -> tuple[float, list[tuple[int, str]]]:
    t0 = time.monotonic()
    procs = [subprocess.Popen(c, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for c in cmds]
    out = []
    for p in procs:
        _, err = p.communicate(timeout=1800)
        out.append((p.returncode, err.strip().splitlines()[-1] if err.strip() else ""))
    return time.monotonic() - t0, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=4)
    ap.add_argument("--n-trials", type=int, default=200)
    args = ap.parse_args()
    import optuna

    from walktune.config import repo_configs_dir
    from walktune.testing.postgres import PostgresServer

    tmp = Path(tempfile.mkdtemp(prefix="walktune-pgload-"))
    data = yaml.safe_load((repo_configs_dir().parent / "studies" / "quickstart.yaml").read_text())
    data.update(name="load", n_trials=args.n_trials, scenarios=[{"initial": "fig4", "duration": 6}],
                base_gains=str(repo_configs_dir() / "gains" / "table2.yaml"))
    data["sampler"] = {"name": "random"}
    study_file = tmp / "load.yaml"
    study_file.write_text(yaml.safe_dump(data, sort_keys=False))
    env = dict(os.environ)
    ok = True
    with PostgresServer() as server:
        url = server.url(server.create_database())
        cmd = [sys.executable, "-c", CLI, "tune", str(study_file), "--storage", url, "--no-progress"]
        wall, results = _run_all([cmd] * args.workers, env)
        trials = optuna.load_study(study_name="load", storage="postgresql+psycopg://" + url.split("://", 1)[1]).trials
        counts = collections.Counter(t.state.name for t in trials)
        unique = len({t.number for t in trials}) == len(trials)
        pids = collections.Counter(t.user_attrs["worker"]["pid"] for t in trials)
        print(f"pg_load: {args.workers} processes at once on an empty PostgreSQL database, {args.n_trials} trials,"
              f" fake rollout; {wall:.1f} s wall")
        for k, (code, last) in enumerate(results):
            print(f"  process {k}: exit {code}" + (f" ({last})" if code else ""))
            ok &= code == 0
        print(f"  trials: {dict(counts)}; numbers unique: {unique}; trials per process: {sorted(pids.values())}")
        ok &= counts.get("COMPLETE") == args.n_trials and len(trials) == args.n_trials and unique
        pg = wall * args.workers / args.n_trials
    log = tmp / "studies.log"
    jwall, jres = _run_all([[sys.executable, "-c", CLI, "tune", str(study_file), "--storage", str(log),
                             "--no-progress"]], env)
    ok &= jres[0][0] == 0
    journal = jwall / args.n_trials
    print(f"  storage overhead per trial (process-seconds per trial, rollout ~0): PostgreSQL {pg * 1000:.0f} ms"
          f" ({args.workers} workers), journal file {journal * 1000:.0f} ms (1 worker)")
    print("pg_load: OK" if ok else "pg_load: FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
