"""`walktune export STUDY -o FILE.yaml`: a trial's complete gain file, with provenance."""
from __future__ import annotations

import argparse
from pathlib import Path

from walktune.cli._tuning import add_study_arguments, check_output_file, report_export, resolve_study
from walktune.errors import ConfigError

_HELP = "write a trial's complete gain file (configs/gains layout) with provenance"
_DESCRIPTION = (
    "Write the gains of a trial (default: the best feasible one) as a complete gain file in the "
    "configs/gains layout, with a provenance: block (study, storage, trial, scores, seed, sampler, "
    "scenarios, walktune version), then print a one-line verdict of the written set (does it walk 10 s from "
    "fig4, fig5 and fig6, on a limit cycle: stride_spread <= 0.5?) and a warning on stderr when the trial is "
    "infeasible. Simulating the file on the study's scenarios, with the compiled kernels that scored the trial "
    "(recorded with it), reproduces the trial's scores exactly; --check does it (and says why, if it cannot use "
    "those kernels). Example: walktune export quickstart -o results/quickstart/best_gains.yaml."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `export` subcommand."""
    parser = subparsers.add_parser("export", help=_HELP, description=_DESCRIPTION)
    add_study_arguments(parser)
    parser.add_argument("--trial", type=int, default=None, metavar="N",
                        help="the trial number (default: the best feasible trial)")
    parser.add_argument("-o", "--output", metavar="FILE.yaml", required=True, help="the gain file to write")
    parser.add_argument("--check", action="store_true",
                        help="re-simulate the written file on the study's scenarios, with the kernels that scored the"
                             " trial, and compare the scores exactly (exit status 1 if they differ)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.results import export_trial, load_study, pick_trial

    if Path(args.output).is_dir():
        raise ConfigError(f"-o {args.output}: is a directory, expected a .yaml file path")
    check_output_file(args.output, "-o")  # an unwritable folder: bad input, refused before the study is read
    name, storage = resolve_study(args.study, args.storage)
    study = load_study(name, storage)
    trial = pick_trial(study, args.trial)
    provenance = export_trial(study, trial, args.output, storage=storage, rollout=args.rollout)
    print(f"wrote {args.output}: trial #{trial.number} of {name}, scores "
          + ", ".join(f"{k} {v:.5g}" for k, v in provenance["scores"].items()))
    report_export(args.output, provenance, rollout=args.rollout)  # the infeasible warning and the verdict
    if args.check:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.tuning.results import check_report

        report = check_report(study, trial, args.output, rollout=args.rollout)
        how = {True: " with the kernels that scored the trial", False: " with this machine's kernels",
               None: ""}[report.pinned]
        for note in report.notes:
            print(f"check: note: {note}")
        if report.diffs:
            print(f"check FAILED: re-simulating the file{how} gives other scores: "
                  + ", ".join(f"{k} {a!r} != {b!r}" for k, (a, b) in report.diffs.items()))
            return 1
        print(f"check: re-simulating the file{how} reproduces the trial's scores exactly")
    return 0
