"""Helpers of the tuning subcommands (tune, studies, best, export, compare):
shared arguments and text output. No heavy imports at module level."""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path
from typing import Any

from walktune.cli._common import positive_int  # one definition for every subcommand
from walktune.errors import ConfigError

__all__ = [
    "add_storage_argument",
    "add_study_arguments",
    "check_output_file",
    "dashboard_hint",
    "report_export",
    "positive_int",
    "resolve_study",
    "format_trial",
    "load_gain_argument",
    "format_best",
]

_STORAGE_HELP = (
    "the study storage: a journal file ending in .log, postgresql://USER[:PASS]@HOST[:PORT]/DB (many machines;"
    " pip install 'walktune[postgres]') or sqlite:///FILE.db (default: the study file's storage:, else"
    " $WALKTUNE_STORAGE, else results/studies.log)"
)


def add_storage_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--storage", metavar="URL", default=None, help=_STORAGE_HELP)


def add_study_arguments(parser: argparse.ArgumentParser) -> None:
    """STUDY (a stored study's name, or its study file; `resolve_study`) and --storage."""
    parser.add_argument("study", metavar="STUDY", help="study name (or its study file)")
    add_storage_argument(parser)


def check_output_file(path: str, option: str) -> None:
    """An output file that can be written later (checked before a study runs; nothing is created)."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.config.atomic import check_writable

    out = Path(path)
    if out.is_dir():
        raise ConfigError(f"{option} {path}: is a directory, expected a file path")
    check_writable(path, option=option)
    if out.exists() and not os.access(out, os.W_OK):
        raise ConfigError(f"{option} {path}: exists and is not writable")


def check_png_file(path: str, option: str) -> None:
    """A plot file: walktune's plots are PNG images, so the name must end in
    .png (x.txt or x.pdf would hold a PNG under a name that says otherwise);
    then `check_output_file`."""
    suffix = Path(path).suffix
    if suffix.lower() != ".png":
        got = f"ends in {suffix!r}" if suffix else "has no suffix"
        raise ConfigError(f"{option} {path}: the name {got}; walktune writes plots as PNG images: give a"
                          " FILE.png")
    check_output_file(path, option)


def dashboard_hint(storage: str | None) -> str:
    """The optuna-dashboard command for a storage (password left out)."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.study_runtime.storage import is_postgres, redact, storage_label

    url = storage_label(storage)
    shown = redact(url)
    if is_postgres(url):
        shown = "postgresql+psycopg://" + shown.split("://", 1)[1]
    return f"optuna-dashboard {shown}" + ("  (with the password in place of ***)" if "***" in shown else "")


def resolve_study(arg: str, storage: str | None) -> tuple[str, str | None]:
    """STUDY (a study name, or a study file whose name and storage are used) ->
    (name, storage)."""
    if arg.endswith((".yaml", ".yml")) or Path(arg).is_file():
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.tuning.spec import load_study_spec

        spec = load_study_spec(arg)
        return spec.name, storage if storage is not None else spec.storage
    return arg, storage


def report_export(path: str, provenance: dict[str, Any], *, rollout: Any = None) -> None:
    """After an export to `path` (its provenance: `walktune.tuning.results.export_trial`): one stderr
    warning when the trial is infeasible (the constraints it violates), and the one-line verdict of the
    written set (`walktune.tuning.verdict`: its walks from fig4, fig5 and fig6, under the study's robot
    profile if it has one, stride_spread) on stdout;
    rollout: the injected rollout (None: the real simulator)."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.controller.gains import Gains
    from walktune.robot.profile import robot_from_dict
    from walktune.tuning.verdict import export_verdict, format_verdict

    if not provenance["feasible"]:
        violated = {k: v for k, v in provenance["constraints"].items() if v > 0}
        print(f"walktune: warning: trial #{provenance['trial']} is infeasible: it violates "
              + ", ".join(f"{k} (by {_num(v)})" for k, v in violated.items()), file=sys.stderr)
    robot = provenance.get("robot")  # the study's profile, as its identity stores it (`walktune.robot`)
    robot = robot_from_dict(robot, f"{path}: provenance.robot") if isinstance(robot, dict) else None
    print(format_verdict(export_verdict(Gains.from_yaml(path), actuation=provenance["actuation"], robot=robot,
                                        rollout=rollout)))


def load_gain_argument(arg: str, storage: str | None, *, option: str = "GAINS", rollout: Any = None
                       ) -> tuple[str, Any]:
    """A GAINS argument: a gain file, a packaged set by name (table2, v0.81), or
    study:NAME[#TRIAL] read from the storage (the best feasible trial, or
    trial TRIAL) -> (label, Gains); a study of another kind of rollout than `rollout` (None: the real
    simulator) is refused."""
    if not arg.startswith("study:"):
        # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
        from walktune.config import resolve_gains_path
        from walktune.controller.gains import Gains

        path = resolve_gains_path(arg, option=option)
        return path.stem, Gains.from_yaml(path)
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.results import load_study, pick_trial, trial_gains

    name, _, number = arg[len("study:"):].partition("#")
    if not name or (number and not number.isdigit()):
        raise ConfigError(f"{arg}: expected study:NAME or study:NAME#TRIAL")
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.study_runtime.worker import check_rollout

    study = load_study(name, storage)
    check_rollout(study, rollout)
    trial = pick_trial(study, int(number) if number else None)
    return f"{name}#{trial.number}", trial_gains(study, trial)


def _num(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return str(x).lower()
    if isinstance(x, float):
        return f"{x:.5g}" if math.isfinite(x) else str(x)
    return str(x)


def format_trial(summary: dict[str, Any], indent: str = "  ") -> str:
    """A trial summary (walktune.tuning.results.trial_summary) as text."""
    objectives = ", ".join(f"{d} {m}" for o in summary["objectives"] for d, m in o.items())
    lines = [f"trial #{summary['trial']}: values {', '.join(_num(v) for v in summary['values'])} ({objectives});"
             f" {'feasible' if summary['feasible'] else 'INFEASIBLE'}"]
    if summary["constraints"]:
        lines.append(indent + "constraints (<= 0 holds): "
                     + ", ".join(f"{k} {_num(v)}" for k, v in summary["constraints"].items()))
    lines.append(indent + "params: " + ", ".join(f"{k} = {_num(v)}" for k, v in summary["params"].items()))
    lines.append(indent + "scores: " + ", ".join(f"{k} {_num(v)}" for k, v in summary["scores"].items()))
    for s in summary["scenarios"]:
        lines.append(f"{indent}  {s['name']}: {s['status']} (t_end {_num(s['t_end'])} s), speed {_num(s['speed'])}"
                     f" m/s, cot_positive {_num(s['cot_positive'])}, double support {_num(s['double_support'])}")
    return "\n".join(lines)


def format_best(study: Any) -> str:
    """The best trial or the Pareto front of a study, as text."""
    # imported here, not at the top: `walktune --help` imports every cli module (start-up speed)
    from walktune.tuning.results import best_trials, trial_summary

    best, feasible = best_trials(study)
    if not best:
        return f"study {study.study_name}: no COMPLETE trial yet"
    if not feasible:
        head = f"study {study.study_name}: no feasible trial; the least infeasible:"
    elif len(best) > 1 or len(study.directions) > 1:
        head = f"study {study.study_name}: Pareto front of {len(best)} feasible trial(s):"
    else:
        head = f"study {study.study_name}: best feasible trial:"
    return "\n".join([head] + [format_trial(trial_summary(study, t)) for t in best])
