"""`walktune tune STUDY.yaml`: run or resume a tuning study."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walktune.cli._common import positive_float, worker_count
from walktune.cli._tuning import add_storage_argument, check_output_file, format_best, positive_int, report_export

_HELP = "run or resume a tuning study (studies/*.yaml)"
_DESCRIPTION = (
    "Run the tuning study of STUDY.yaml, or resume it: a study of the same name in the same storage "
    "continues until --n-trials trials are complete. A progress bar shows the best feasible value so far; "
    "Ctrl-C stops cleanly and keeps every finished trial (run the command again to continue). "
    "Example, the quick start: walktune tune studies/quickstart.yaml --export results/quickstart/best_gains.yaml "
    "--compare-with configs/gains/table2.yaml. Several `walktune tune` processes (or machines, with --storage "
    "postgresql://...) on one study share its n_trials. Exit status 0 done, 1 a worker died or trials kept "
    "failing, 2 bad input, 130 / 143 interrupted by SIGINT / SIGTERM."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `tune` subcommand."""
    parser = subparsers.add_parser("tune", help=_HELP, description=_DESCRIPTION)
    parser.add_argument("study", metavar="STUDY.yaml", help="the study file, or the name of a packaged study ("
                        "quickstart, efficient_walking_cmaes, ...; `walktune init DIR` copies them)")
    parser.add_argument("--n-trials", type=positive_int, default=None, metavar="N",
                        help="total number of complete trials wanted (default: the study's n_trials)")
    parser.add_argument("--workers", type=worker_count, default=1, metavar="K",
                        help="worker processes on the same storage (default: 1)")
    add_storage_argument(parser)
    parser.add_argument("--timeout", type=positive_float, default=None, metavar="S",
                        help="stop starting new trials after S seconds")
    parser.add_argument("--export", metavar="FILE.yaml", default=None,
                        help="then write the best trial's complete gain file (with provenance) to FILE.yaml and"
                             " print its verdict: does it walk 10 s from fig4, fig5 and fig6, on a limit cycle?")
    parser.add_argument("--compare-with", metavar="GAINS.yaml", action="append", default=[],
                        help="then compare the best trial with this gain file (or packaged set: table2, v0.81)"
                             " on the study's scenarios (repeatable)")
    parser.add_argument("--report", metavar="DIR", default=None,
                        help="then write the study's report, DIR/report.html (as `walktune report`)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate, run the study, report, export, compare; returns the exit status."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune import interrupt
    from walktune.config import resolve_gains_path, resolve_study_path
    from walktune.controller.gains import Gains
    # (the tuning package alone takes ~0.5 s to import)
    from walktune.tuning.results import export_trial, load_study, pick_trial, trial_gains
    from walktune.tuning.spec import load_study_spec
    from walktune.tuning.study import run_study

    spec = load_study_spec(resolve_study_path(args.study))  # a file, or a packaged study by name
    # bad files fail before the run; a packaged set by name (table2, v0.81) is a file too
    paths = [resolve_gains_path(p, option="--compare-with") for p in args.compare_with]
    others = [(path.stem, Gains.from_yaml(path)) for path in paths]
    if args.export is not None:
        check_output_file(args.export, "--export")
    if args.report is not None:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.report import check_out_dir

        check_out_dir(args.report, "--report")
    storage = args.storage if args.storage is not None else spec.storage

    result = run_study(spec, n_trials=args.n_trials, workers=args.workers, storage=args.storage,
                       timeout=args.timeout, progress=not args.no_progress, rollout=args.rollout)
    added = result.n_complete - result.n_before
    print(f"study {result.study_name} ({result.storage}): {result.n_complete} complete trials"
          f" ({added} new, {result.elapsed:.0f} s, {added / max(result.elapsed, 1e-9):.2f} trials/s)"
          f"{'; ' + result.note if result.note else ''}")
    if result.interrupted:
        print("interrupted: the finished trials are kept; run the same command again to continue")
        return interrupt.exit_status()
    study = load_study(spec.name, storage)
    print(format_best(study))
    if result.failures:
        for line in result.failures:
            print(f"walktune: error: worker {line}", file=sys.stderr)
        return 1

    if args.report is not None:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.report import build_report

        path = build_report(spec.name, out=args.report, storage=storage, progress=not args.no_progress,
                            rollout=args.rollout)
        print(f"wrote {path}")
    if not args.export and not others:
        return 0
    best = pick_trial(study, None)
    if args.export:
        provenance = export_trial(study, best, args.export, storage=storage, rollout=args.rollout)
        print(f"wrote {args.export} (trial #{best.number} of {spec.name})")
        report_export(args.export, provenance, rollout=args.rollout)  # the verdict (and a warning if infeasible)
    if others:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.tuning.compare import format_comparison, run_comparison

        label = Path(args.export).stem if args.export else f"{spec.name}#{best.number}"
        gain_sets = [(label, trial_gains(study, best))] + others
        runs = run_comparison(gain_sets, spec.scenarios, actuation=spec.actuation, target_speed=spec.target_speed,
                              rollout=args.rollout)
        print(f"\ncomparison on the study's scenarios ({spec.actuation} mode):")
        print(format_comparison(runs, spec.scenarios))
    return 0
