"""`walktune optimize`: gradient refinement of the gains on the periodic gait (IPOPT)."""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import walktune as wt
from walktune.cli._common import add_actuation_argument, positive_float
from walktune.cli._tuning import check_output_file
from walktune.errors import ConfigError
from walktune.version import version

_HELP = "refine gains by gradient on the periodic gait (multiple shooting, IPOPT) and verify by simulation"
#: --form: the optimiser's two transcriptions of the stride
FORMS = ("rk4", "cycle")
#: --nodes: the cycle form's shooting nodes per stride (`walktune.optimize.cycle_steps.NODE_COUNTS`; not imported
#: here: `walktune --help` would load CasADi)
NODE_COUNTS = (1, 2)
_DESCRIPTION = (
    "Simulate the start gains to their converged gait, read one stride's mode sequence, and optimise "
    "the chosen gains on that periodic orbit with CasADi's IPOPT (multiple shooting over the stride, "
    "RK4 of the simulator's own flow, exact derivatives): minimum cot_positive at the target speed. "
    "The result is then simulated by the hybrid simulator for 20 s (metrics over 5-10 s, the last stride "
    "compared with the orbit); only a gain set whose simulated "
    "gait follows the NLP's orbit is written. --form cycle instead takes the gait's limit cycle as one node "
    "(or, with --nodes 2, a node at each heel strike): "
    "the gains and the stride's start are the variables, the closure P(z, g) = z a constraint, with the exact "
    "derivatives of one traced stride through its events (no RK4 grid, no compile of the stride NLP), and "
    "floquet_max <= --floquet-bound a constraint. Exit status 0 verified and written, 1 not verified (or "
    "IPOPT found nothing that verifies; nothing written), 2 bad input. Example: walktune optimize "
    "--gains configs/gains/tuned_efficient.yaml --initial fig4 --actuation joints --speed 0.81 "
    "--space all --max-iter 30 --out results/optimized.yaml"
)


#: --objective: the values of `walktune.optimize.nlp.Objective` that a user
#: asks for (written out: importing walktune.optimize while the parser is
#: built would slow `--help`; tests/test_optimize_objective.py checks them)
OBJECTIVE_CHOICES = ("cot", "cot_absolute")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the `optimize` subcommand."""
    p = subparsers.add_parser("optimize", help=_HELP, description=_DESCRIPTION)
    p.add_argument("--gains", metavar="YAML", default=None,
                   help="start gain file, or a packaged set by name (default: table2, Table II)")
    p.add_argument("--from-study", metavar="NAME", default=None,
                   help="start from a study's best feasible trial instead of --gains")
    p.add_argument("--trial", type=int, default=None, metavar="N",
                   help="with --from-study: start from this trial (default: its best feasible one; a study with"
                        " several objectives needs one)")
    p.add_argument("--storage", metavar="URL", default=None, help="the study storage (with --from-study)")
    p.add_argument("--initial", metavar="NAME", default="fig4",
                   help="start state (configs/initial_states.yaml: fig4, fig5, fig6; default fig4)")
    add_actuation_argument(p, help="joints: torques of eq. (15) (the paper); ideal: Q_d drives the model"
                                   " (default joints)")
    p.add_argument("--speed", type=positive_float, default=0.81, metavar="M/S",
                   help="target average speed, m/s (default 0.81)")
    p.add_argument("--speed-tol", type=float, default=0.0, metavar="M/S",
                   help="0: the average speed equals --speed; > 0: it stays within --speed +- this (default 0)")
    p.add_argument("--space", metavar="FILE|all", default="all",
                   help="the gains to vary: a YAML file with a study-style space: mapping, or 'all' (every"
                        " nonzero Table II entry within 0.25-4x its value, angles +-15 deg; default all)")
    p.add_argument("--form", choices=FORMS, default="rk4",
                   help="rk4 (default): multiple shooting with an RK4 node every --step s over the stride's phases,"
                        " compiled as one CasADi NLP (minutes of compile on first use); cycle: one node per stride (or --nodes 2)"
                        " (the limit cycle's closure with the exact stride derivatives of the simulator's traced"
                        " stride; its events must stay the same) and a floquet_max bound")
    p.add_argument("--floquet-bound", type=positive_float, default=None, metavar="RHO",
                   help="with --form cycle: the bound on floquet_max, the spectral radius of the stride map's"
                        " Jacobian at the limit cycle (default 0.5)")
    p.add_argument("--nodes", type=int, choices=NODE_COUNTS, default=None,
                   help="with --form cycle: shooting nodes per stride, 1 (default: the stride's start) or 2 (one at"
                        " each heel strike: the step map's exact derivatives, the stride's monodromy their product)")
    p.add_argument("--objective", choices=OBJECTIVE_CHOICES, default="cot",
                   help="cot: positive joint work per weight and distance (cot_positive); cot_absolute")
    p.add_argument("--max-iter", type=int, default=30, metavar="N", help="IPOPT iterations (default 30)")
    p.add_argument("--rounds", type=int, default=1, metavar="N",
                   help="up to N rounds: each round after the first restarts IPOPT on the simulated gait of the"
                        " previous round's verified gains; stops at the first round without a better verified"
                        " gait (default 1)")
    p.add_argument("--max-time", type=positive_float, default=None, metavar="S",
                   help="wall-time budget of the whole command, s: start gait, compile of the flows (refused at"
                        " once when its measured time does not fit), initial guess, IPOPT and verification"
                        " (default: none)")
    p.add_argument("--tol", type=positive_float, default=1e-5, metavar="TOL", help="IPOPT tolerance (default 1e-5)")
    p.add_argument("--step", type=positive_float, default=None, metavar="S",
                   help="RK4 step of the NLP, s (--form rk4 only; default 0.0025)")
    p.add_argument("--verify-initials", default="", metavar="A,B",
                   help="also verify from these initial states (e.g. fig5,fig6)")
    p.add_argument("--out", metavar="FILE.yaml", required=True, help="the gain file to write (only if verified)")
    p.add_argument("--robot", metavar="NAME|FILE", default=None,
                   help="robot profile; only paper (the default) applies: the optimizer's compiled model has no"
                        " actuator limits, rotor inertia or joint friction")
    p.set_defaults(func=run)


#: m/s: the fastest --speed: the walking limit of this biped, sqrt(g l) for
#: its 0.88 m leg (Froude number 1), is 2.9 m/s
MAX_SPEED = 3.0
#: s: the RK4 step of the NLP: at most a few steps per phase of the
#: shortest phases (0.1 s) above, an NLP 25 times the default's below
STEP_RANGE = (1e-4, 0.05)
DEFAULT_STEP = 0.0025


def _check_form(args: argparse.Namespace) -> None:
    """The options that only one --form takes: ConfigError for the other."""
    if args.form == "cycle":
        for bad, why in ((args.step is not None, f"--step {args.step}: the RK4 step of --form rk4"),
                         (args.objective != "cot", f"--objective {args.objective}: the stride's cot_positive only"),
                         (args.rounds != 1, f"--rounds {args.rounds}: one round (IPOPT restarts on the exact limit"
                                            " cycle: no drift to restart from)")):
            if bad:
                raise ConfigError(f"--form cycle does not take {why}; drop it or use --form rk4")
    elif args.nodes is not None:
        raise ConfigError(f"--nodes {args.nodes}: only --form cycle has shooting nodes per stride; add --form cycle")
    elif args.floquet_bound is not None:
        raise ConfigError(f"--floquet-bound {args.floquet_bound:g}: only --form cycle bounds floquet_max;"
                          " add --form cycle")


def run(args: argparse.Namespace) -> int:
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    import shlex

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config import did_you_mean, gains_path, load_initial_states, resolve_gains_path
    from walktune.optimize.budget import Deadline

    deadline = Deadline.after(args.max_time)  # --max-time bounds the whole command, from here
    # every argument is checked before any work: the output first (a read-only folder
    # would otherwise discard a verified result after minutes of IPOPT)
    check_output_file(args.out, "--out")
    if args.robot is not None:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.robot import load_robot

        robot = load_robot(args.robot)
        if not robot.is_paper:
            raise ConfigError(f"--robot {args.robot}: optimize cannot apply a robot profile (its direct shooting "
                              "model has no torque limits, rotor inertia, friction or sampling); optimize on paper,"
                              " then judge the result with walktune simulate/compare --robot")
    if args.speed > MAX_SPEED:
        raise ConfigError(f"--speed {args.speed:g}: expected a walking speed of at most {MAX_SPEED:g} m/s (this"
                          " biped's walking limit, sqrt(g l) with its 0.88 m leg, is 2.9 m/s)")
    _check_form(args)
    if args.step is None:
        args.step = DEFAULT_STEP
    if not STEP_RANGE[0] <= args.step <= STEP_RANGE[1]:
        raise ConfigError(f"--step {args.step:g}: expected an RK4 step from {STEP_RANGE[0]:g} to"
                          f" {STEP_RANGE[1]:g} s (default 0.0025)")
    known = load_initial_states()
    for option, names in (("--initial", [args.initial]),
                          ("--verify-initials", [n for n in args.verify_initials.split(",") if n])):
        for name in names:
            if name not in known:
                raise ConfigError(f"{option} {name}: unknown initial state; known: {', '.join(known)}"
                                  + did_you_mean(name, known))
    if not 0.0 <= args.speed_tol < args.speed:
        raise ConfigError(f"--speed-tol {args.speed_tol:g}: expected 0 <= tol < --speed {args.speed:g}")
    if args.max_iter < 1:
        raise ConfigError(f"--max-iter {args.max_iter}: expected a positive number of iterations")
    if args.rounds < 1:
        raise ConfigError(f"--rounds {args.rounds}: expected a positive number of rounds")
    if args.from_study and args.gains:
        raise ConfigError("--from-study and --gains: give one start, not both")
    if args.trial is not None and not args.from_study:
        raise ConfigError(f"--trial {args.trial}: picks a trial of --from-study STUDY; give the study too")

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed); this loads CasADi
    import numpy as np

    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.controller.gains import Gains
    # (the optimize package loads CasADi and its NLP: ~1.5 s)
    from walktune.optimize.refine import refine
    from walktune.optimize.selection import load_selection
    from walktune.optimize.sequence import StartGaitError

    table2 = Gains.from_yaml(gains_path("table2"))  # the reference of --space all: the packaged Table II
    if args.from_study:
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.tuning.results import load_study, pick_trial, trial_gains

        study = load_study(args.from_study, args.storage)
        trial = pick_trial(study, args.trial)
        gains, source = trial_gains(study, trial), f"study {args.from_study}, trial {trial.number}"
    else:
        path = str(resolve_gains_path(args.gains or "table2"))  # a file, or a packaged set by name (default table2)
        gains, source = Gains.from_yaml(path), path
    selection = load_selection(spec=args.space, start=gains, reference=table2)
    biped = wt.Biped.default()
    q0 = np.asarray(wt.initial_state(args.initial), float)
    others = {}
    for name in [n for n in args.verify_initials.split(",") if n and n != args.initial]:
        others[name] = np.asarray(wt.initial_state(name), float)
    print(f"start: {source}, {args.actuation}, from {args.initial}; target {args.speed:g} m/s; {selection.describe()}")
    sys.stdout.flush()

    def progress(it, f, viol):
        print(f"iter {it:4d}  objective {f:.6f}  constraint violation {viol:.3e}", flush=True)

    def round_report(r, res):
        if args.rounds == 1:
            return
        if res.verified:
            sim = res.verification.sim
            got = (f"verified {res.candidate}: simulated cot_positive {sim['cot_positive']:.4f} (5-10 s),"
                   f" {sim['cot_stride']:.4f} (last stride) at {sim['speed']:.4f} m/s")
        else:
            got = "nothing verified" + (": " + "; ".join(res.verification.reasons) if res.verification else "")
        print(f"round {r}: IPOPT {res.status} after {res.iterations} iterations; {got}", flush=True)

    def trust_report(r):
        box = f"round {r.round} (gains within +-{r.delta:.3g} of their scale): IPOPT {r.status}, {r.iterations} it.;"
        if r.accepted:
            print(f"{box} accepted: limit cycle cot_positive {r.cot:.5f} at {r.speed:.4f} m/s, floquet_max"
                  f" {r.rho:.4f}", flush=True)
        else:
            print(f"{box} not accepted: {r.why}", flush=True)

    try:
        if args.form == "cycle":
            # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
            from walktune.optimize.cycle_refine import DEFAULT_BOUND, refine_cycle

            start_name = args.initial
            touching = known[start_name].contact
            bound = DEFAULT_BOUND if args.floquet_bound is None else args.floquet_bound
            res = refine_cycle(biped=biped, gains=gains, selection=selection, actuation=args.actuation, q0=q0,
                               touching=touching, start_name=start_name, speed=args.speed, speed_tol=args.speed_tol,
                               bound=bound, max_iter=args.max_iter, tol=args.tol, verify_initials=others,
                               progress=progress, deadline=deadline, round_report=trust_report,
                               nodes=args.nodes or 1)
        else:
            res = refine(biped=biped, gains=gains, selection=selection, actuation=args.actuation, q0=q0,
                         start_name=args.initial, speed=args.speed, speed_tol=args.speed_tol, objective=args.objective,
                         max_iter=args.max_iter, tol=args.tol, h=args.step, verify_initials=others,
                         progress=progress, deadline=deadline, rounds=args.rounds, round_report=round_report)
    except StartGaitError as exc:
        raise ConfigError(f"--gains {source} from {args.initial}: {exc}") from None
    print(f"IPOPT: {res.status} after {res.iterations} iterations, {res.seconds:.0f} s"
          f" ({res.per_iteration:.1f} s per iteration); NLP {res.sizes}")
    if "total" in res.timing:
        cpu = res.timing["total"][1]
        parts = ", ".join(f"{k} {v[1]:.1f} s in {v[2]}" for k, v in res.timing.items() if k != "total")
        print(f"IPOPT CPU time {cpu:.0f} s ({cpu / max(res.iterations, 1):.1f} s per iteration; {parts})")
    if res.rejected:  # the cycle form's strides that left the start's events, fell or missed the section
        print(f"rejected strides (IPOPT cut its step back): {len(res.rejected)}; first: {res.rejected[0]}")
    print(f"start gait (simulator): speed {res.start['speed']:.4f} m/s, cot_positive {res.start['cot_positive']:.4f}"
          f" (5-10 s), {res.start['cot_stride']:.4f} (last stride); NLP at the start {res.nlp_start_cot:.4f}")
    if res.verification is not None:
        print(res.verification.summary())
    if res.note:  # what the time budget cut short
        print(f"walktune: {res.note}", file=sys.stderr)
    if not res.verified:
        print("no verified gain set: nothing written" + ("" if res.verification or res.note else
              " (no candidate was feasible enough to simulate)"))
        return 1
    verification, values = res.verified_candidate()
    sim = verification.sim
    print(f"verified ({res.candidate}): simulated cot_positive {sim['cot_positive']:.4f} (5-10 s),"
          f" {sim['cot_stride']:.4f} (last stride) at {sim['speed']:.4f} m/s,"
          f" floquet_max {res.floquet_max:.3f} ("
          + ("the exact fixed point of the verified gains)" if args.form == "cycle" else "monodromy of the NLP's stride)"))

    out_gains = replace(selection.gains(gains, values), name=Path(args.out).stem,
                        description=f"walktune optimize from {source} ({args.actuation}, {args.speed:g} m/s)")
    runs = {k: {kk: (float(vv) if not isinstance(vv, str) else str(vv)) for kk, vv in m.items()}
            for k, m in verification.runs.items()}
    out_gains.to_yaml(args.out, provenance={
        "command": "walktune optimize " + " ".join(shlex.quote(a) for a in sys.argv[2:]) if sys.argv[1:2] == ["optimize"]
        else "walktune optimize",
        "start": source, "actuation": args.actuation, "target_speed": args.speed, "space": selection.how,
        "speed_tol": args.speed_tol, "objective": args.objective, "form": args.form,
        **({"floquet_bound": bound, "nodes": args.nodes or 1} if args.form == "cycle" else {}), "ipopt_status": res.status, "iterations": res.iterations,
        "simulated": runs, "nlp_cot": res.nlp_cot, "floquet_max": res.floquet_max,
        "walktune_version": version(),
    })
    print(f"wrote {args.out}")
    return 0
