"""`walktune pareto STUDY --out FILE.png`: the Pareto front of a multi-objective study."""
from __future__ import annotations

import argparse

from walktune.cli._tuning import add_study_arguments, check_output_file, resolve_study
from walktune.errors import ConfigError
from walktune.plant.variant import Actuation

_HELP = "draw the Pareto front of a multi-objective study, with gain sets marked on it"
_DESCRIPTION = (
    "Extract the feasible non-dominated trials of a study with two or more objectives (each objective's "
    "direction respected, infeasible trials excluded), print them, and draw the first two objectives to a PNG. "
    "--mark LABEL=GAINS.yaml evaluates a gain file on the study's own scenarios, target speed and scores and "
    "places it on the plot; append @ideal or @joints to run it in that actuation mode, and @START (e.g. @fig5) "
    "to run it from that one of the study's starts only. STUDY is a study name "
    "or its study file. Example: walktune pareto studies/pareto_cot_push.yaml --out results/front.png "
    "--mark 'Table II=configs/gains/table2.yaml@ideal' --mark 'CMA-ES=configs/gains/tuned_efficient.yaml'."
)


_MODES = tuple(a.value for a in Actuation)


def _mark(text: str) -> tuple[str, str, Actuation | None, str | None]:
    """LABEL=GAINS.yaml[@MODE][@START] -> (label, path, mode or None, start or None)."""
    label, sep, rest = text.partition("=")
    if not sep or not label.strip() or not rest.strip():
        raise argparse.ArgumentTypeError(f"expected LABEL=GAINS.yaml[@ideal|@joints][@START], got {text!r}")
    path, *tags = rest.strip().split("@")
    modes = [Actuation(t) for t in tags if t in _MODES]
    starts = [t for t in tags if t not in _MODES]
    if len(modes) > 1 or len(starts) > 1 or "" in tags or not path:
        raise argparse.ArgumentTypeError(f"{text!r}: expected LABEL=GAINS.yaml[@ideal|@joints][@START], at most"
                                         " one mode and one start")
    return label.strip(), path.strip(), (modes[0] if modes else None), (starts[0] if starts else None)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `pareto` subcommand."""
    parser = subparsers.add_parser("pareto", help=_HELP, description=_DESCRIPTION)
    add_study_arguments(parser)
    parser.add_argument("--out", metavar="FILE.png", required=True, help="the plot to write (PNG)")
    parser.add_argument("--mark", metavar="LABEL=GAINS.yaml[@MODE][@START]", type=_mark, action="append", default=[],
                        help="a gain file to evaluate and place on the plot (repeatable); about 30 s each when the"
                             " study scores push_margin or floquet_max")
    parser.add_argument("--title", default="", help="plot title (default: study, trial counts)")
    parser.set_defaults(func=run)


def _fmt(values) -> str:
    return ", ".join(f"{v:.4g}" for v in values)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import resolve_gains_path
    from walktune.controller.gains import Gains
    # (the tuning package alone takes ~0.5 s to import)
    from walktune.tuning.pareto import evaluate_mark, mark_scenarios, pareto_front, plot_front
    from walktune.tuning.results import load_study

    if not args.out.lower().endswith(".png"):
        raise ConfigError(f"--out = {args.out!r}: expected a file name ending in .png")
    check_output_file(args.out, "--out")  # before the marks' simulations, not after them
    name, storage = resolve_study(args.study, args.storage)
    study = load_study(name, storage)
    front = pareto_front(study)  # single objective: ConfigError before any simulation
    gains = []
    for label, path, mode, start in args.mark:  # check and load every mark before running any
        mark_scenarios(study, start=start, label=label)
        gains.append((label, path, mode, start, Gains.from_yaml(resolve_gains_path(path, option="--mark"))))
    marks = [evaluate_mark(study, g, label=label, source=path, actuation=mode, start=start, rollout=args.rollout)
             for label, path, mode, start, g in gains]
    objectives = ", ".join(f"{d} {m}" for m, d in zip(front.metrics, front.directions))
    print(f"study {front.study}: {len(front.trials)} complete trials, {front.n_feasible} feasible;"
          f" Pareto front ({objectives}) of {len(front.front)}:")
    for t in front.front_points:
        print(f"  trial #{t.number}: {_fmt(t.values)}")
    for m in marks:
        state = "feasible" if m.feasible else ("did not walk every start" if not m.walked else "infeasible")
        cons = ", ".join(f"{k} {v:.4g}" for k, v in m.constraints.items())
        where = f", from {m.start} only" if m.start else ""
        print(f"  mark {m.label} ({m.source}, {m.actuation}{where}): {_fmt(m.values)}; {state}"
              + (f" ({cons})" if cons else ""))
    out = plot_front(front, args.out, marks=marks, title=args.title)
    print(f"wrote {out}")
    return 0 if front.front else 1
