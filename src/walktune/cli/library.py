"""`walktune library LIBRARY.yaml`: build (or resume) the speed library, or report it."""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

from walktune.cli._common import positive_float, worker_count
from walktune.errors import ConfigError

_HELP = "build the speed library (verified gains per target speed) or print its table"
_DESCRIPTION = (
    "Build or resume the speed library of LIBRARY.yaml (e.g. studies/speed_library.yaml): for each target speed, "
    "a pycma study warm-started from its neighbour's result, then the best feasible trials checked (every start "
    "within the speed tolerance, the Fig. 11 pushes, the Fig. 12 model error with early stop); the first that "
    "passes is exported to the file's out_dir as vX.XX.yaml with its measured figures in a header. It resumes "
    "where it stopped; --timeout bounds the run. --report prints the table of entries and what the last build "
    "found for the other speeds. Example: walktune library studies/speed_library.yaml --workers 2."
)


def _speeds(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        values = ()
    if not values:
        raise argparse.ArgumentTypeError(f"expected speeds in m/s like 0.81,0.9, got {text!r}")
    return values


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `library` subcommand."""
    parser = subparsers.add_parser("library", help=_HELP, description=_DESCRIPTION)
    parser.add_argument("library", metavar="LIBRARY.yaml", help="the speed-library file")
    parser.add_argument("--speeds", type=_speeds, default=None, metavar="V,V",
                        help="build only these of the file's speeds, m/s (default: all, nearest first_speed first)")
    parser.add_argument("--workers", type=worker_count, default=1, metavar="K",
                        help="processes for the candidates of a generation and the checks (default: 1)")
    parser.add_argument("--timeout", type=positive_float, default=None, metavar="S",
                        help="start no new study or check after S seconds")
    parser.add_argument("--work-dir", metavar="DIR", default=None,
                        help="the build's study files, storage and records (default: the file's work_dir:)")
    parser.add_argument("--out-dir", metavar="DIR", default=None,
                        help="where verified entries are written and looked for (default: the file's out_dir:), e.g."
                             " a trial build under results/ that leaves configs/gains/speeds alone")
    stop = parser.add_mutually_exclusive_group()  # each one stops: both at once would drop one silently
    stop.add_argument("--report", action="store_true", help="print the library's table and stop (no simulation)")
    stop.add_argument("--plot", metavar="DIR", default=None,
                        help="write DIR/cot_vs_speed.png and DIR/double_support_vs_speed.png (the entries beside the"
                             " paper's three gaits in both modes, simulated, and their published values) and stop")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.library import build_library, format_report, load_library_spec

    lib = load_library_spec(args.library)
    if args.work_dir is not None or args.out_dir is not None:
        lib = replace(lib, work_dir=Path(args.work_dir) if args.work_dir is not None else lib.work_dir,
                      out_dir=Path(args.out_dir) if args.out_dir is not None else lib.out_dir)
    if args.report:
        print(format_report(lib))
        return 0
    if args.plot is not None:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.config.atomic import check_output_dir
        from walktune.library.plots import plot_library

        check_output_dir(args.plot, option="--plot")  # before the simulations, not after them

        for path in plot_library(lib, args.plot, workers=args.workers):
            print(f"wrote {path}")
        return 0
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import check_writable

    # before any work: the entries' and the records' folders can be written (or made)
    for folder, option in ((lib.out_dir, "--out-dir" if args.out_dir is not None else f"{args.library}: out_dir:"),
                           (lib.work_dir, "--work-dir" if args.work_dir is not None else f"{args.library}: work_dir:")):
        if folder.exists() and not folder.is_dir():
            raise ConfigError(f"{option} {folder}: exists and is not a directory")
        check_writable(folder, option=option, folder=True)
    if args.speeds is not None:
        unknown = [v for v in args.speeds if not any(abs(v - s) < 1e-9 for s in lib.speeds)]
        if unknown:
            raise ConfigError(f"--speeds = {unknown[0]:g}: not a speed of {args.library}"
                              f" ({', '.join(f'{s:g}' for s in sorted(lib.speeds))})")
    # the command as typed (after global options such as -v), else its equivalent
    at = sys.argv.index("library") if "library" in sys.argv[1:] else -1
    command = " ".join(["walktune", "library"] + sys.argv[at + 1:]) if at > 0 else \
        f"walktune library {args.library} --workers {args.workers}"
    start = time.monotonic()
    outcomes = build_library(lib, speeds=args.speeds, workers=args.workers, timeout=args.timeout,
                             progress=not args.no_progress, command=command, on_outcome=_print_outcome,
                             rollout=args.rollout)
    print(f"library: {sum(o.entry is not None for o in outcomes)} of {len(outcomes)} speeds have an entry;"
          f" this run took {time.monotonic() - start:.0f} s with --workers {args.workers}")
    return 0


def _print_outcome(o) -> None:
    """One speed's lines: its status, the refine stage's outcome, each candidate's checks."""
    extra = f" -> {o.entry}" if o.entry else ""
    print(f"{o.speed:.2f} m/s: {o.status} ({o.trials} trials, {o.feasible} feasible, {o.elapsed:.0f} s){extra}")
    if o.refine:
        print(f"    refine: {o.refine}")
    for c in o.candidates:
        print(f"    trial #{c['trial']} (cot {c['cot']:.4f}): "
              + "; ".join(f"{k['name']}: {k['summary']}" for k in c["checks"]))
    sys.stdout.flush()
