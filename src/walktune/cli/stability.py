"""`walktune stability`: fixed point, Floquet multipliers, gait sensitivity,
push margins and basin sample of a gait (walktune.stability)."""
from __future__ import annotations

import argparse
import json
import math
import sys

import walktune as wt
from walktune.cli._common import (add_actuation_argument, add_friction_argument, add_robot_argument, friction_of, check_output_dir, jsonable, load_robot_arg, resolve_initial,
                                  seed_int, terrain_spec)
from walktune.errors import ConfigError

_HELP = "stability of a gait: fixed point, Floquet multipliers, GSN, push margins, basin"
_DESCRIPTION = (
    "Find the gait's period-one fixed point on a Poincare section (Newton-Raphson on the simulator's "
    "return map), its Floquet multipliers (floquet_max < 1: perturbations decay by about that factor "
    "per stride), the gait sensitivity norm for a floor step and a push, the largest forward/backward "
    "0.2 s push at right mid-stance it recovers from, and the fraction of random perturbations it "
    "returns from. Example: walktune stability --gains configs/gains/table2.yaml --initial fig4 "
    "--actuation ideal. Exit status 0 done, 1 the gait does not walk or has no fixed point, 2 bad input."
)


#: the values of `walktune.stability.return_map.Section` (written out: importing
#: walktune.stability while the parser is built would slow `--help` by 0.6 s;
#: tests/test_sim_options.py checks that they are the enum's)
SECTION_CHOICES = ("stride", "step")


def _section(text: str) -> str:
    if text not in SECTION_CHOICES:
        raise argparse.ArgumentTypeError(f"invalid section {text!r} (choose {' or '.join(SECTION_CHOICES)})")
    return text


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `stability` subcommand."""
    p = subparsers.add_parser("stability", help=_HELP, description=_DESCRIPTION)
    p.add_argument("--gains", metavar="YAML|NAME", default=None,
                   help="gain file or packaged set name (table2, table2_fast, v0.81, ...; default: v0.81, the"
                        " speed library's 0.81 m/s gait)")
    p.add_argument("--initial", metavar="NAME|YAML", default="fig4",
                   help="initial state the gait starts from (fig4, fig5, fig6 or a YAML file; default: fig4)")
    add_actuation_argument(p, help="default: joints")
    p.add_argument("--section", type=_section, default="stride",
                   help="Poincare section: stride (right heel strike to the next, default) or step (to the next"
                        " left heel strike, mirrored left-right)")
    p.add_argument("--method", choices=("exact", "fd"), default=None,
                   help="the return map's Jacobian: exact (variational equations and saltation matrices through one"
                        " stride, or one step squared for a left-right symmetric gait; the default; stride section"
                        " only) or fd (central differences, the step checked by"
                        " halving it; the default with --robot, whose actuators the exact tangents do not model)")
    p.add_argument("--stride-jacobian", action="store_true",
                   help="with the exact method: the stride's own Newton and Jacobian DP for a symmetric gait too"
                        " (one step squared is the exact derivative of two steps, whose held contacts are re-solved"
                        " at the step: it differs from DP by that drift, a few 1e-6 of the largest entry at most)")
    p.add_argument("--basin-samples", type=int, default=12, metavar="N", help="basin sample size (default 12)")
    p.add_argument("--basin-radius", type=float, default=0.05, metavar="R",
                   help="norm of the basin perturbations, reduced units (default 0.05)")
    p.add_argument("--seed", type=seed_int, metavar="N", default=0, help="seed of the basin sample (default 0)")
    p.add_argument("--quick", action="store_true", help="fixed point and multipliers only")
    p.add_argument("--terrain", type=terrain_spec, default=None, metavar="SPEC",
                   help="the ground: flat or slope:DEG (a limit cycle needs a ground that repeats; default: flat)")
    add_robot_argument(p)
    add_friction_argument(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="write DIR/stability.json, DIR/multipliers.png and DIR/decay.png")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import resolve_gains_path
    from walktune.controller.gains import Gains

    if args.basin_samples < 1:
        raise ConfigError(f"--basin-samples {args.basin_samples}: expected a positive whole number")
    if not args.basin_radius > 0:
        raise ConfigError(f"--basin-radius {args.basin_radius:g}: expected a positive number")
    if args.method == "exact" and args.section != "stride":
        raise ConfigError(f"--method exact --section {args.section}: the exact Jacobian is of the stride section only;"
                          " use --method fd")
    terrain = args.terrain
    if terrain is not None and terrain.kind not in ("flat", "slope"):
        raise ConfigError(f"--terrain {terrain.spec}: the stability analysis needs a ground that repeats from stride"
                          " to stride (flat or slope:DEG): a gait has no fixed point on it; try walktune simulate")
    gains_path = resolve_gains_path(args.gains)
    gains = Gains.from_yaml(gains_path)
    spec, from_file = resolve_initial(args.initial)
    robot = load_robot_arg(args, (args.actuation,))
    if robot is not None and args.method == "exact":
        raise ConfigError(f"--method exact --robot {args.robot}: the exact tangents model the paper's actuators only;"
                          " use --method fd")
    friction = friction_of(args, robot)  # --friction, else the profile's friction_mu
    if math.isfinite(friction) and args.method == "exact":
        raise ConfigError(f"--method exact --friction {friction:g}: the exact Jacobian's saltation matrices do not"
                          " cover the stick/slip events; use --method fd")
    method = args.method or ("fd" if robot is not None or args.section != "stride" or math.isfinite(friction)
                             else "exact")
    if args.stride_jacobian and method != "exact":
        raise ConfigError(f"--stride-jacobian: it chooses the exact method's route, and the method here is {method}"
                          " (--robot, --friction and --section step use fd)")
    out = check_output_dir(args.out) if args.out else None

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    import numpy as np

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.stability import PARTS, analyze

    biped = wt.Biped.default()
    slope = terrain.line_angle if terrain is not None else 0.0
    q0 = np.asarray(spec.q, float) if from_file else np.asarray(wt.initial_state(spec.name, biped, slope), float)
    parts = () if args.quick else PARTS
    rep = analyze(biped, gains, q0, actuation=args.actuation, touching=spec.contact or None, section=args.section,
                  slope=slope,
                  parts=parts, basin_n=args.basin_samples, basin_r=args.basin_radius, seed=args.seed,
                  qdot0=np.asarray(spec.qdot, float) if from_file else None, method=method, robot=robot,
                  route="stride" if args.stride_jacobian else "auto",
                  friction=friction)
    data = jsonable(rep.to_dict())
    data["gains"] = str(gains_path)
    data["initial"] = args.initial
    data["actuation"] = args.actuation
    data["terrain"] = terrain.spec if terrain is not None else "flat"
    if math.isfinite(friction):
        data["friction"] = friction
    if robot is not None:
        data["robot"] = robot.name
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.config import atomic_write

        with atomic_write(out / "stability.json", "w") as fh:
            fh.write(json.dumps(data, indent=1) + "\n")
        if rep.status == "ok":
            # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads
            # CasADi
            from walktune.stability.plots import plot_decay, plot_multipliers

            plot_multipliers(rep.multipliers, out / "multipliers.png")
            if rep.decay:
                plot_decay(rep.decay["distances"], rep.floquet_max, out / "decay.png", drift=rep.decay["drift"])
    if args.json:
        print(json.dumps(data))
    else:
        print(_format(rep, data))
        if out is not None:
            print(f"wrote {out}/stability.json" + (", multipliers.png, decay.png" if rep.status == "ok" else ""))
    sys.stdout.flush()
    if rep.status != "ok":
        if not args.json:
            print(f"walktune: error: no stability analysis: {rep.reason}", file=sys.stderr)
        return 1
    return 0


def _f(x, fmt):
    return "n/a" if x is None else format(x, fmt)


def _units(names):
    return ["rad/s" if n.startswith("d") else "rad" for n in names]


def _leading(mode: dict) -> str:
    """The mode's leading scaled components: '+0.71 th, -0.37 th3, ...' (a complex
    pair: modulus and phase, '0.71 th, 0.37 th3 @-40 deg'), or why there are none."""
    if mode["negligible"]:
        return "~0 (below the FD Jacobian's accuracy: a collapsed direction, no mode)"
    parts = []
    for name in mode["leading"]:
        re, im = mode["scaled"][name]
        if mode["multiplier"][1] == 0.0:
            parts.append(f"{re:+.2f} {name}")
        else:
            parts.append(f"{math.hypot(re, im):.2f} {name}" + (f" @{math.degrees(math.atan2(im, re)):+.0f} deg"
                                                              if abs(im) > 5e-3 else ""))
    return ", ".join(parts)


def _format(rep, data) -> str:
    if rep.status != "ok":
        return f"status                 {rep.status}\nreason                 {rep.reason}"
    lines = [f"status                 {rep.status}   (section: {rep.section}; coordinates: {', '.join(rep.names)})",
             f"fixed point residual   {rep.fixed_point_residual:.3g}   ({rep.iterations} Newton iterations"
             + (": on the step map (a symmetric gait), the last on the stride)" if rep.route == "step map" else ")"),
             f"period                 {rep.period:.4f} s   step length {rep.step_length:.4f} m",
             ("Jacobian               exact (variational equations and saltation matrices through one "
              + ("step, squared: the stride of a symmetric gait)" if rep.route == "step map" else "stride)")
              if rep.fd_step == 0.0 else
              f"FD step                {rep.fd_step:g}   (multipliers change by {_f(data['fd_step_change'], '.2g')}"
              " when it is halved)"),
             "multipliers (modulus; the eigenvector's leading components, in units of each coordinate's range"
             " over a stride:",
             "  " + ", ".join(f"{n} {v:.3g} {u}" for n, v, u in
                                       zip(rep.names, rep.coordinate_scale, _units(rep.names))) + ")"]
    for m, mode in zip(rep.multipliers, rep.modes):
        lines.append(f"  {m.real:+.5f} {m.imag:+.5f}i   |{abs(m):.5f}|   {_leading(mode)}")
    lines.append(f"floquet_max            {rep.floquet_max:.4f}")
    for k, v in data["gsn"].items():
        unit = "m" if k == "floor_step" else "N s"
        lines.append(f"GSN {k:<18} {_f(v, '.4g')}   (per {unit})")
    if data["push_margin"]:
        pm = data["push_margin"]
        lines.append(f"push margin            forward {pm['forward']:.0f} N, backward {pm['backward']:.0f} N"
                     f"   (0.2 s at t = {pm['t_push']:.2f} s after the strike)")
    if data["basin"]:
        b = data["basin"]
        lines.append(f"basin                  {b['fraction']:.2f}   ({b['n']} perturbations of norm {b['r']:g})")
    if data["decay"]:
        d = data["decay"]
        lines.append(f"measured decay ratio   {_f(d['measured_ratio'], '.4f')}   (drift from z* over"
                     f" {len(d['drift'])} strides: {_f(d['max_drift'], '.2g')})")
    return "\n".join(lines)
