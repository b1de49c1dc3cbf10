"""Benchmark: a study's wall time with the floquet_max score off and on (central differences, exact, exact_quick).

A small copy of studies/pareto_cot_floquet.yaml (the tuned_efficient box in
`joints`, three 10 s starts fig4/5/6; cot and floquet_max objectives) with
N trials of the random sampler (seed 11: the same gains in every run, so
the runs differ only in the score) in a temporary storage, run in this
process (workers 1) three times: floquet_max off (cot only), on with the
central-difference Jacobian (the studies' default, `stability_method: fd`) and on
with the exact one (`stability_method: exact` in the study file), and with exact_quick (the exact DP
of the trial's strike kept within 1e-3 of z*, `walktune.stability.sensitivity.score_point`), both with
a symmetric trial's step map first (today's rule) and with the stride's rule alone (`exact_quick (stride
rule)`: `score_point.trial_is_symmetric` forced False, the rule before it).
An untimed exact run first compiles the tangent kernels of the trials'
contact modes (once per machine). Prints the wall times and this process's CPU times
(the study runs in it; less moved by other processes on a shared machine),
their ratios to the run without the score, and the trials' floquet_max of both methods
(their largest difference).

    python bench/study_stability.py [--trials N]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import yaml

from walktune.config.paths import repo_configs_dir
from walktune.stability.sensitivity import score_point
from walktune.tuning.results import load_study
from walktune.tuning.spec import load_study_spec
from walktune.tuning.study import run_study

ROOT = repo_configs_dir().parent


def _spec(tmp: Path, name: str, trials: int, floquet: bool, method: str = "fd"):
    src = yaml.safe_load((ROOT / "studies" / "pareto_cot_floquet.yaml").read_text())
    src.update(name=f"bench_{name}", n_trials=trials, sampler={"name": "random"}, stability_method=method,
               storage=str(tmp / f"{name}.log"), base_gains=str(ROOT / "configs" / "gains" / "tuned_efficient.yaml"))
    if not floquet:
        src["objectives"] = [o for o in src["objectives"] if "floquet_max" not in o.values()]
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(src))
    return load_study_spec(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=6)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        # untimed: the exact run once, so that the tangent kernels of the trials' contact modes are compiled
        # (once per machine) before the timed runs
        run_study(_spec(Path(tmp), "warm", args.trials, True, "exact"), workers=1, progress=False)
        runs = {}
        for name, floquet, method in (("off", False, "fd"), ("fd", True, "fd"), ("exact", True, "exact"),
                                      ("exact_quick (stride rule)", True, "exact_quick"),
                                      ("exact_quick", True, "exact_quick")):
            spec = _spec(Path(tmp), name.split()[0] + ("_stride" if "stride" in name else ""), args.trials,
                         floquet, method)
            symmetric = score_point.trial_is_symmetric
            if "stride" in name:
                score_point.trial_is_symmetric = lambda *a, **k: False
            try:
                t0, c0 = time.perf_counter(), time.process_time()
                run_study(spec, workers=1, progress=False)
                runs[name] = (time.perf_counter() - t0, load_study(spec.name, spec.storage), time.process_time() - c0)
            finally:
                score_point.trial_is_symmetric = symmetric
        base, cpu_base = runs["off"][0], runs["off"][2]
        print("| floquet_max | trials | wall (s) | x off | CPU (s) | x off (CPU) |")
        print("| --- | --- | --- | --- | --- | --- |")
        for name, (t, _, cpu) in runs.items():
            print(f"| {name} | {args.trials} | {t:.1f} | {t / base:.2f} | {cpu:.2f} | {cpu / cpu_base:.2f} |")
        values = {}
        for name in ("fd", "exact", "exact_quick (stride rule)", "exact_quick"):
            # the unpenalized score (the objective values carry the constraints' penalties)
            values[name] = [tr.user_attrs.get("scores", {}).get("floquet_max") for tr in runs[name][1].trials]
        for name in ("exact", "exact_quick (stride rule)", "exact_quick"):
            diffs = [abs(a - b) for a, b in zip(values["fd"], values[name]) if a is not None and b is not None]
            print(f"floquet_max {name}: {values[name]}\n"
                  f"largest |fd - {name}|: {max(diffs) if diffs else float('nan'):.2e}")
        print(f"floquet_max fd: {values['fd']}")

if __name__ == "__main__":
    main()
