"""`walktune simulate`: one rollout of the biped under a gain set; prints its metrics."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from walktune.cli._common import (
    RunInputs,
    add_run_arguments,
    check_output_dir,
    format_metrics,
    load_run_inputs,
    metrics_json,
    positive_int,
)
from walktune.cli._rollout import rollout
from walktune.cli._tuning import check_output_file
from walktune.cli.animate import add_size_argument, animate_result, check_animate_argument
from walktune.errors import ConfigError

_HELP = "simulate one walk and print its metrics"
_DESCRIPTION = (
    "Simulate the seven-link biped under a gain set from an initial state and print the metrics "
    "(status, speed, cost of transport, steps, ...). With no options: the speed library's 0.81 m/s gait "
    "(v0.81) from fig4 for 10 s in joints, which walks. Example: walktune simulate "
    "--gains configs/gains/table2.yaml --initial fig4 --duration 10 --actuation ideal. Exit status 0 when the run "
    "was carried out (also when the biped fell: the status says so, and one line on stderr what to try), 2 for "
    "bad input."
)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `simulate` subcommand."""
    parser = subparsers.add_parser("simulate", help=_HELP, description=_DESCRIPTION)
    add_run_arguments(parser)
    parser.add_argument("--json", action="store_true", help="print one JSON object of the metrics (NaN as null)")
    parser.add_argument("--out", metavar="DIR", default=None,
                        help="also write DIR/trajectory.npz (t, q, qdot, u, forces, active, leg_states),"
                             " DIR/trajectory.csv (the same, one named column with its unit each), DIR/metrics.json,"
                             " DIR/stick_figure.png, DIR/time_series.png (as --plot) and DIR/gains.yaml (the gains"
                             " used)")
    parser.add_argument("--csv", metavar="FILE", default=None,
                        help="also write the recorded trajectory as CSV: t, q, qdot, the joint torques u, the contact"
                             " forces, the held constraints and leg states, with a header of names and units")
    parser.add_argument("--plot", metavar="FILE.png", default=None,
                        help="also plot the run against time: forward speed, torso and joint angles, joint torques"
                             " and the contact points' normal forces (as the paper's Figs. 7-8)")
    parser.add_argument("--animate", metavar="FILE", default=None,
                        help="also write the walk as an animation, FILE.gif (Pillow) or FILE.mp4 (needs ffmpeg);"
                             " as `walktune animate`")
    parser.add_argument("--fps", type=positive_int, default=20, metavar="N",
                        help="frames per second of --animate (default: 20; a GIF needs one that divides 100)")
    add_size_argument(parser, " of --animate")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Validate, simulate, report; returns the exit status."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.cli._hints import print_fall_hint

    inputs = load_run_inputs(args)
    out = check_output_dir(args.out) if args.out else None
    if args.plot and not args.plot.lower().endswith(".png"):
        raise ConfigError(f"--plot {args.plot}: expected a .png file")
    for option, path in (("--csv", args.csv), ("--plot", args.plot)):
        if path is not None:
            check_output_file(path, option)
    animation = check_animate_argument(args.animate, args.fps, option="--animate", size=args.size) if args.animate else None
    biped, result = rollout(inputs)
    text = metrics_json(result.metrics, result.reason)
    if out is not None:
        _write_outputs(out, result, text, biped, inputs, args)
    if args.csv:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
        from walktune.sim.trajectory_table import write_csv

        write_csv(result, args.csv)
    if args.plot:
        _plot_run(args.plot, result, inputs)
    if animation is not None:
        note = animate_result(biped, result, inputs, animation, args.fps, size=args.size)
    if args.json:
        print(text)
    else:
        print(format_metrics(result.metrics, result.reason))
        if out is not None:
            print(f"wrote {out}/trajectory.npz, trajectory.csv, metrics.json, stick_figure.png, time_series.png,"
                  " gains.yaml")
        for path in (args.csv, args.plot):
            if path:
                print(f"wrote {path}")
        if animation is not None:
            print(note)
    sys.stdout.flush()
    print_fall_hint(result, inputs)
    return 0


def _title(result, inputs: RunInputs) -> str:
    speed = result.metrics.get("speed")
    title = f"{inputs.gains.name or inputs.gains_path.stem} from {inputs.initial.name}: {result.status}"
    if isinstance(speed, float) and speed == speed:
        title += f", {speed:.2f} m/s"
    return title


def _plot_run(path, result, inputs: RunInputs) -> None:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune import plots

    plots.run_time_series(path, t=result.t, q=result.q, qdot=result.qdot, u=result.u, forces=result.forces,
                          title=f"{_title(result, inputs)} ({inputs.actuation})")


def _write_outputs(out: Path, result, metrics_text: str, biped, inputs: RunInputs, args) -> None:
    """The run's files, each written atomically."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    import numpy as np

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune import plots
    from walktune.config import atomic_write, write_text_atomic
    from walktune.sim.trajectory_table import write_csv

    arrays = dict(t=result.t, q=result.q, qdot=result.qdot, u=result.u, active=result.active,
                  leg_states=result.leg_states)
    if result.forces is not None:
        arrays["forces"] = result.forces
    with atomic_write(out / "trajectory.npz", "wb") as handle:
        np.savez_compressed(handle, **arrays)
    write_csv(result, out / "trajectory.csv")
    write_text_atomic(out / "metrics.json", metrics_text + "\n")
    plots.stick_figure(biped, result.t, result.q, out / "stick_figure.png", title=_title(result, inputs),
                       slope=inputs.slope, terrain=inputs.terrain)
    _plot_run(out / "time_series.png", result, inputs)
    inputs.gains.to_yaml(out / "gains.yaml", provenance={
        "command": "walktune simulate",
        "gains_file": str(inputs.gains_path),
        "initial": args.initial,
        "duration": inputs.duration,
        "slope_deg": args.slope,
        "terrain": inputs.terrain.spec if inputs.terrain is not None else "flat",
        "actuation": inputs.actuation,
        "dt": inputs.dt,
        "pushes": [list(p) for p in inputs.pushes],
        "biped": str(inputs.biped_path) if inputs.biped_path else "default",
    })
