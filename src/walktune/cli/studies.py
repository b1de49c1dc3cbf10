"""`walktune studies`: the studies in a storage, with trial counts and best values."""
from __future__ import annotations

import argparse
import json

from walktune.cli._tuning import add_storage_argument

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
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from walktune.tuning.results import list_studies
    from walktune.tuning.storage import storage_label

    rows = list_studies(args.storage)
    if args.json:
        print(json.dumps({"storage": storage_label(args.storage), "studies": [
            {"name": r.name, "sampler": r.sampler, "directions": list(r.directions), "objectives": list(r.objectives),
             "counts": r.counts,
             "best": [{"trial": n, "values": list(v), "feasible": f} for n, v, f in r.best]}
            for r in rows]}))
        return 0
    if not rows:
        print(f"no studies in {storage_label(args.storage)}")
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
    print(f"storage: {storage_label(args.storage)}")
    for row in table:
        print("  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip())
    return 0
