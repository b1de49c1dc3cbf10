"""`walktune reproduce`: every experiment of the paper's Section IV-B, one report."""
from __future__ import annotations

import argparse
import logging
import sys

from walktune.cli._common import check_output_dir, positive_int, seed_int, worker_count
from walktune.errors import ConfigError
from walktune.experiments.names import EXPERIMENTS

log = logging.getLogger(__name__)

_HELP = "run the paper's experiments and write REPORT.md with the paper's figures beside ours"
_DESCRIPTION = (
    "Reproduce Section IV-B of Braun & Goldfarb (2009): speeds (Figs. 4-9), Table III (Fig. 10), push recovery "
    "(Fig. 11), model uncertainty (Fig. 12), slopes (Figs. 13-14) and the speed range, each in the actuation "
    "modes given. Writes OUT/REPORT.md (the paper beside ours, with verdicts), OUT/summary.json and the figures "
    "as PNG. The full run takes 10-30 minutes on 2 cores; --quick is a smoke test with short horizons. "
    "Exit status 0 when the report was written (whatever the verdicts), 1 when it was written but a rollout "
    "raised (an error, never a fall), 2 for bad input."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `reproduce` subcommand."""
    parser = subparsers.add_parser("reproduce", help=_HELP, description=_DESCRIPTION)
    parser.add_argument("--only", metavar="NAME,...", default=None,
                        help=f"run only these experiments (comma-separated; default all: {', '.join(EXPERIMENTS)})")
    parser.add_argument("--out", metavar="DIR", default="results/reproduction",
                        help="output folder (default: results/reproduction)")
    parser.add_argument("--modes", metavar="MODE,...", default="ideal,joints",
                        help="actuation modes, comma-separated: ideal, joints (default: ideal,joints)")
    parser.add_argument("--quick", action="store_true",
                        help="smoke test: 2-3 s runs, 3 uncertainty runs, a two-point sweep (not the paper's numbers)")
    parser.add_argument("--workers", type=worker_count, default=2, metavar="N",
                        help="processes for the batches (default: 2)")
    parser.add_argument("--trials", type=positive_int, default=None, metavar="N",
                        help="uncertainty runs (default: 100, or 3 with --quick)")
    parser.add_argument("--seed", type=seed_int, metavar="N", default=0, help="seed of the uncertainty draws (default: 0)")
    parser.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars on stderr")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate, run the experiments, write the report; returns the exit status."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    from walktune.experiments.suite import Settings, parse_modes, parse_only

    try:
        only = parse_only(args.only)
    except ValueError as exc:
        raise ConfigError(f"--only {args.only}: {exc}") from None
    try:
        modes = parse_modes(args.modes)
    except ValueError as exc:
        raise ConfigError(f"--modes {args.modes}: {exc}") from None
    out = check_output_dir(args.out)
    kwargs = {"only": only, "modes": modes, "workers": args.workers, "seed": args.seed,
              "figures": not args.no_figures}
    if args.trials is not None:
        kwargs["trials"] = args.trials
    settings = Settings.quick_settings(**kwargs) if args.quick else Settings(**kwargs)

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    from walktune.experiments.suite import reproduce

    log.info("reproducing %s in %s into %s", ", ".join(only), ", ".join(modes), out)
    rep, path = reproduce(settings, out, progress=not args.no_progress)
    n_png = sum(len(v) for v in rep.figures.values())
    print(f"wrote {path}, {out / 'summary.json'} and {n_png} figures")
    print("wall time: " + ", ".join(f"{k} {v:.0f} s" for k, v in rep.wall.items()))
    sys.stdout.flush()
    raised = rep.raised()
    if raised:
        name, first = raised[0]
        print(f"walktune: error: {len(raised)} rollouts raised (errors, not falls: the verdicts they enter are not"
              f" to be trusted): {name}: {first.label}: {first.reason}", file=sys.stderr)
        return 1
    return 0
