"""`walktune storage init|check|repair`: create, check and repair a study storage."""
from __future__ import annotations

import argparse
from pathlib import Path

from walktune.cli._tuning import add_storage_argument
from walktune.errors import ConfigError

_HELP = "create, check or repair a study storage (journal file or database)"
_DESCRIPTION = (
    "init: create an empty storage once, before workers start (a journal file, or the Optuna schema of a "
    "PostgreSQL database: walktune storage init postgresql://USER:PASS@HOST/DB). check: report whether every "
    "record is readable (exit status 1 if not). repair: move a torn last record of a journal aside to a "
    "timestamped backup (no complete record is ever dropped) and fail the RUNNING trials of workers of this "
    "machine that are gone. Example: walktune storage check."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `storage` subcommand."""
    parser = subparsers.add_parser("storage", help=_HELP, description=_DESCRIPTION)
    parser.add_argument("action", choices=("init", "check", "repair"), help="what to do")
    parser.add_argument("url", nargs="?", default=None, metavar="URL",
                        help="the storage (same as --storage; default: $WALKTUNE_STORAGE, else results/studies.log)")
    add_storage_argument(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.study_runtime.storage import init_storage, is_journal, open_storage, redact, storage_label

    if args.url is not None and args.storage is not None and args.url != args.storage:
        raise ConfigError(f"URL {redact(args.url)!r} and --storage {redact(args.storage)!r}: give one of them")
    url = args.url if args.url is not None else args.storage
    source = "URL" if args.url is not None else "--storage"
    label = redact(storage_label(url))
    if args.action == "init":
        print(init_storage(url, source=source))
        return 0
    if is_journal(url):
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.tuning.study_runtime.journal import repair, scan

        if not Path(storage_label(url)).exists():
            raise ConfigError(f"{source} = {label!r}: no such storage")
        if args.action == "check":
            report = scan(storage_label(url))
            print(report.describe() + ("" if report.ok else ": run `walktune storage repair`"
                                       if not report.bad_line else ""))
            if not report.ok:
                return 1
        else:
            report, backup = repair(storage_label(url))
            if report.torn_line:
                print(f"{report.describe()}: " + (f"moved it to {backup}; {report.records} records kept"
                                                  if backup else "added the newline"))
            else:
                print(report.describe())
    storage = open_storage(url, create=False, source=source)
    n_studies, stale = _trials(storage, url, repair=args.action == "repair")
    print(f"{label}: {n_studies} studies readable" + (f"; {stale}" if stale else ""))
    return 0


def _trials(storage, url, repair: bool) -> tuple[int, str]:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads Optuna
    import optuna
    from optuna.trial import TrialState

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.study_runtime.lease import fail_stale
    from walktune.tuning.study_runtime.storage import storage_lock

    summaries = optuna.get_all_study_summaries(storage, include_best_trial=False)
    running, failed = 0, []
    for s in summaries:
        study = optuna.load_study(study_name=s.study_name, storage=storage, sampler=optuna.samplers.RandomSampler())
        if repair:
            with storage_lock(url):
                sampler = study.user_attrs.get("walktune", {}).get("identity", {}).get("sampler")
                failed += fail_stale(study, retry=sampler not in (None, "pycma"), heartbeat=False)
        running += len(study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)))
    for line in failed:
        print(line)
    return len(summaries), f"{running} trials RUNNING" if running else ""
