"""Benchmark: does the README's recipe for configs/gains/tuned_efficient.yaml reproduce it?

The recipe is `walktune tune studies/efficient_walking_cmaes.yaml` (600
trials of pycma CMA-ES, 5 scenarios of 10 s in `joints`). This script runs
it in a fresh journal storage (a temporary folder; --workers processes, 5-20
minutes), or reads an existing run's journal (--journal FILE), and prints:

- the best feasible trial: its number and value (cot_positive);
- whether that trial is the committed file's (its provenance: trial, value,
  scores), and what the run's trial of the committed number scored;
- what re-simulating the committed file on the study's scenarios gives now
  (the same simulator as the run), against its recorded scores.

    python bench/recipe_tuned_efficient.py [--workers 2] [--keep DIR]
    python bench/recipe_tuned_efficient.py --journal results/recipe/studies.log

Not run in CI (600 trials). Exit status 0 when the run's best trial is the
committed file's trial with the same scores, 1 when it is not (the
README then has to say what the recipe gives).
"""
from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUDY = ROOT / "studies" / "efficient_walking_cmaes.yaml"
COMMITTED = ROOT / "configs" / "gains" / "tuned_efficient.yaml"


def _walktune() -> list[str]:
    return [sys.executable, "-c", "import sys; from walktune.cli import main; sys.exit(main())"]


def _run_recipe(folder: Path, workers: int) -> Path:
    """`walktune tune STUDY --workers W --storage folder/studies.log`; returns the journal."""
    log = folder / "studies.log"
    folder.mkdir(parents=True, exist_ok=True)
    cmd = [*_walktune(), "tune", str(STUDY), "--workers", str(workers), "--storage", str(log), "--no-progress"]
    print("running:", " ".join(["walktune", *cmd[3:]]), flush=True)
    start = time.monotonic()
    done = subprocess.run(cmd, cwd=ROOT)
    print(f"recipe: exit {done.returncode}, {time.monotonic() - start:.0f} s wall", flush=True)
    if done.returncode != 0:
        raise SystemExit(done.returncode)
    return log


def _same_scores(stored: dict, committed: dict) -> list[str]:
    """The score names whose values differ (the committed file may name stride_spread `stability`)."""
    old = {("stride_spread" if k == "stability" else k): v for k, v in committed.items()}
    new = {("stride_spread" if k == "stability" else k): v for k, v in stored.items()}
    return [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2, help="worker processes of the recipe run (default 2)")
    parser.add_argument("--journal", type=Path, default=None,
                        help="read this finished run's journal instead of running the recipe")
    parser.add_argument("--keep", type=Path, default=None, help="run the recipe into this folder and keep it")
    args = parser.parse_args(argv)

    from walktune.controller.gains import Gains
    from walktune.tuning.evaluate import evaluate, on_demand
    from walktune.tuning.results import load_study, pick_trial, study_scenarios
    from walktune.tuning.spec import load_study_spec

    spec = load_study_spec(STUDY)
    tmp = None
    if args.journal is not None:
        log = args.journal
    else:
        folder = args.keep or Path(tempfile.mkdtemp(prefix="walktune-recipe-"))
        tmp = None if args.keep else folder
        log = _run_recipe(folder, args.workers)
    try:
        study = load_study(spec.name, str(log))
        best = pick_trial(study, None)
        _, provenance = Gains.load_with_provenance(COMMITTED)
        print(f"best feasible trial: #{best.number}, cot {best.value:.5f} (of {len(study.trials)} trials in {log})")
        print(f"committed {COMMITTED.relative_to(ROOT)}: trial #{provenance['trial']}, cot"
              f" {provenance['values'][0]:.5f}")
        differ = _same_scores(best.user_attrs.get("scores", {}), provenance["scores"])
        matches = best.number == provenance["trial"] and not differ
        print("the recipe reproduces the committed file" if matches else
              "the recipe does NOT reproduce the committed file"
              + (f" (scores differ: {', '.join(differ)})" if best.number == provenance["trial"] else ""))
        same = [t for t in study.trials if t.number == provenance["trial"]]
        if same and same[0].values:
            t = same[0]
            scores = t.user_attrs.get("scores", {})
            print(f"this run's trial #{t.number}: value {t.values[0]:.5f} (cot {scores.get('cot', float('nan')):.5f},"
                  f" speed {scores.get('speed', float('nan')):.4f} m/s),"
                  f" {'feasible' if all(c <= 0 for c in t.constraints.values()) else 'INFEASIBLE'}")
        named = {o.metric for o in spec.objectives} | {c.metric for c in spec.constraints}
        now = evaluate(Gains.from_yaml(COMMITTED), study_scenarios(study), actuation=spec.actuation,
                       target_speed=spec.target_speed, scores=on_demand(named)).scores()
        recorded = {("stride_spread" if k == "stability" else k): v for k, v in provenance["scores"].items()}
        print(f"re-simulating the committed file now: cot {now['cot']:.5f}, speed {now['speed']:.4f} m/s"
              f" (recorded: cot {recorded['cot']:.5f}, speed {recorded['speed']:.4f} m/s;"
              f" {'the same' if _same_scores(now, recorded) == [] else 'differs: made by an older simulator'})")
        return 0 if matches else 1
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
