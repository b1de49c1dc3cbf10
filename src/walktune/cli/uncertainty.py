"""`walktune uncertainty`: the Fig. 12 experiment, a wrong model in the controller's eq. (15)."""
from __future__ import annotations

import argparse
import json
import logging
import math
import sys

from walktune.cli._common import (
    add_gait_arguments,
    check_output_dir,
    check_sampled_world,
    load_gait,
    modes_of,
    nonnegative_float,
    positive_int,
    worker_count,
    seed_int,
)
from walktune.cli._common import jsonable
from walktune.errors import ConfigError
from walktune.plant.variant import Actuation

log = logging.getLogger(__name__)

_HELP = "walk with a perturbed M and A in the controller (Fig. 12); count the falls"
_DESCRIPTION = (
    "Run a gait TRIALS times with the mass matrix M and the constraint matrix A that eq. (15) uses varied "
    "element-wise, M_ij (1 + n1_ij), A_ij (1 + n2_ij), n ~ N(0, SIGMA^2) drawn once per run (n1 symmetric), "
    "while the plant keeps the exact ones. Draws whose perturbed M is not positive definite along the exact "
    "model's run are redrawn with the next seed derived from --seed. In ideal mode the plant receives Q_d plus the "
    "torque error E (u_model - u_exact). Example: walktune uncertainty --trials 100 --sigma 0.1 --seed 0. "
    "Exit status 0 when the runs were carried out, 1 when one raised (an error, never a fall), 2 for bad input."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `uncertainty` subcommand."""
    parser = subparsers.add_parser("uncertainty", help=_HELP, description=_DESCRIPTION)
    add_gait_arguments(parser, sim_duration=10.0)
    parser.add_argument("--trials", type=positive_int, default=100, metavar="N", help="runs (default: 100)")
    parser.add_argument("--sigma", type=nonnegative_float, default=0.1,
                        help="standard deviation of the relative errors n (default: 0.1)")
    parser.add_argument("--seed", type=seed_int, metavar="N", default=0, help="seed of the draws (default: 0)")
    parser.add_argument("--workers", type=worker_count, default=2, metavar="N", help="processes (default: 2)")
    parser.add_argument("--json", action="store_true", help="print one JSON object instead of the summary")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="also write DIR/fig12_MODE.png (forward speed of every run) and DIR/uncertainty.json")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate, simulate, report; returns the exit status."""
    spec = load_gait(args)
    check_sampled_world(spec.robot, model_error=args.sigma > 0)  # every draw is a wrong controller model
    out = check_output_dir(args.out) if args.out else None
    if args.sigma > 1.0:
        raise ConfigError(f"--sigma {args.sigma:g}: expected at most 1 (a relative error of 100 %)")

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.experiments.uncertainty import START_WINDOW, run_uncertainty

    results = run_uncertainty(args.trials, args.sigma, args.seed, modes_of(args), spec, args.sim_duration,
                              workers=args.workers, progress=not args.json)
    data = {}
    for mode, r in results.items():
        data[mode] = {
            "trials": len(r.trials), "walked": r.walked, "stalled": r.stalled,
            "falls": r.falls, "early_falls": r.early_falls, "fall_times": r.fall_times(),
            "redraws": r.redraws, "non_pd_runs": r.non_pd_runs, "errors": r.errors,
            "nominal": r.nominal.status, "seeds": [t.draw.seed for t in r.trials],
        }
        if mode == Actuation.IDEAL:
            data[mode]["model_error_applied"] = r.ideal_effective()
    top = {"gait": spec.label, "sigma": args.sigma, "seed": args.seed, "modes": data}
    if math.isfinite(spec.ground_friction()):
        top["friction"] = spec.ground_friction()
    text = json.dumps(jsonable(top), allow_nan=False)
    if out is not None:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
        from walktune.config import write_text_atomic
        from walktune.experiments.figures import uncertainty_figures

        write_text_atomic(out / "uncertainty.json", text + "\n")
        uncertainty_figures(results, out)
    if args.json:
        print(text)
    else:
        for mode, d in data.items():
            print(f"{spec.label} ({mode}), sigma {args.sigma:g} (relative), seed {args.seed}: {d['walked']} of {d['trials']}"
                  f" walked, {d['stalled']} stalled, {d['falls']} fell ({d['early_falls']} before {START_WINDOW:g} s); {d['redraws']}"
                  f" draws redrawn (non-PD M), {d['non_pd_runs']} runs met a non-PD M; exact model: {d['nominal']}")
    sys.stdout.flush()
    raised = [t.summary for r in results.values() for t in r.trials if t.summary.status == "error"]
    if raised:
        print(f"walktune: error: {len(raised)} runs raised (errors, not counted as falls): {raised[0].label}:"
              f" {raised[0].reason}", file=sys.stderr)
        return 1
    return 0
