"""`walktune studies`: the studies in a storage, with trial counts and best values."""
from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from walktune.cli._tuning import add_storage_argument, check_png_file, dashboard_hint
from walktune.errors import ConfigError

_HELP = "list the tuning studies in a storage"
_DESCRIPTION = (
    "List the studies of a storage (default results/studies.log): name, sampler, trials by state "
    "(COMPLETE, FAIL, RUNNING, ...) and the best feasible value(s). Example: walktune studies."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `studies` subcommand."""
    parser = subparsers.add_parser("studies", help=_HELP, description=_DESCRIPTION)
    add_storage_argument(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--plot", metavar="FILE.png", default=None,
                        help="also plot the convergence of the single-objective studies: best feasible value"
                             " against the number of complete trials, one curve per study")
    parser.add_argument("--only", metavar="NAMES", default=None,
                        help="comma-separated study names to list and plot (default: all)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.results import list_studies
    from walktune.tuning.study_runtime.storage import storage_label

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.study_runtime.storage import is_journal, redact

    if args.plot:
        check_png_file(args.plot, "--plot")
    label = redact(storage_label(args.storage))
    if args.storage is None and is_journal(None) and not Path(label).exists():
        print(f"no studies yet: {label} does not exist (walktune tune STUDY.yaml creates it)")
        return 0
    rows = list_studies(args.storage)
    if args.only is not None:
        wanted = [n.strip() for n in args.only.split(",") if n.strip()]
        missing = [n for n in wanted if n not in {r.name for r in rows}]
        if missing:
            from walktune.config.fields import did_you_mean  # here: walktune.config loads PyYAML (start-up)

            raise ConfigError(f"--only {args.only}: no study {missing[0]!r} in {label}"
                              + did_you_mean(missing[0], [r.name for r in rows]))
        rows = [r for r in rows if r.name in wanted]
    if args.plot:
        _plot(args.plot, [r.name for r in rows if len(r.directions) == 1], args.storage)
    if args.json:
        print(json.dumps({"storage": label, "studies": [
            {"name": r.name, "sampler": r.sampler, "directions": list(r.directions), "objectives": list(r.objectives),
             "counts": r.counts,
             "best": [{"trial": n, "values": list(v), "feasible": f} for n, v, f in r.best]}
            for r in rows]}))
        return 0
    if not rows:
        print(f"no studies in {label}")
        return 0
    table = [("study", "sampler", "complete", "fail", "running", "best")]
    for r in rows:
        if not r.best:
            best = "-"
        elif len(r.best) > 1 or len(r.directions) > 1:
            best = f"Pareto front of {len(r.best)}" + ("" if r.best[0][2] else " (none feasible)")
        else:
            n, values, feasible = r.best[0]
            best = f"{r.objectives[0] if r.objectives else 'value'} = {values[0]:.5g} (#{n})"
            best += "" if feasible else " INFEASIBLE"
        table.append((r.name, r.sampler, str(r.counts.get("COMPLETE", 0)), str(r.counts.get("FAIL", 0)),
                      str(r.counts.get("RUNNING", 0)), best))
    widths = [max(len(row[j]) for row in table) for j in range(len(table[0]))]
    print(f"storage: {label}")
    for row in table:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip())
    print(f"dashboard: {dashboard_hint(args.storage)}")
    return 0


def _plot(path: str, names: list[str], storage: str | None) -> None:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.plots import time_series
    from walktune.tuning.results import convergence, load_study

    series: dict[str, Any] = {}
    for name in names:
        study = load_study(name, storage)
        sampler = study.user_attrs.get("walktune", {}).get("identity", {}).get("sampler", "?")
        series[f"{name} ({sampler})"] = convergence(study)
    time_series(path, series, "best feasible value", title="convergence: best feasible value so far",
                xlabel="complete trials")
    print(f"wrote {path}")
