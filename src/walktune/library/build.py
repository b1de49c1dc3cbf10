"""Building the speed library: one warm-started study per speed, checks, export.

For each target speed, in build order (the first speed, then outwards by
distance from it; `LibrarySpec.speeds`):

1. Skip it when its entry OUT_DIR/vX.XX.yaml exists (a resumed build).
2. Warm start: WORK_DIR/warm/vX.XX.yaml, written once when the speed is
   first reached and reused after (the study's identity holds its base
   gains): per_speed's base_gains for a speed that names one, else the
   library's base gains for the first speed; otherwise the
   neighbour's exported entry, else the neighbour study's best trial
   (feasible with the lowest cot, else the least infeasible). A speed whose
   neighbour has no trial yet waits for a later run.
3. The speed's study (pycma, started from the warm start; study constraints:
   the cheap criteria) runs or resumes to trials_per_speed COMPLETE trials
   (trials_from_entry when it starts from the neighbour's entry).
4. Candidates: the best `candidates` feasible trials by cot, distinct
   parameters. Each must have every start within +-speed_tol of the target
   (from its stored per-start speeds: free), reach per_speed's
   min_push_margin when the file asks for one (both push margins of the
   first start's gait, a few seconds), then pass the checks in order
   (`walktune.library.verify.SimulatorChecks`: pushes, then the model error
   with early stop). Each candidate's outcome is recorded in
   WORK_DIR/verified/vX.XX/trialN.json, so that a resumed build never runs a
   check twice. The first candidate that passes is measured and exported.
   When none passes and the file sets max_trials, the study runs on, its
   trial count more at a time, and `candidates` more are checked (the
   cheapest first), until one passes or the study has max_trials trials.

5. Refine (when the file's refine: or per_speed's asks,
   `walktune.library.refine`): the exported entry is refined by `walktune
   optimize` within a trust region and re-checked; the refined gains
   replace it only if they cost less and pass every check, and the entry
   records either outcome (an entry refined with the current settings is
   not refined again; WORK_DIR/refined/vX.XX.json holds the stage's
   progress). An entry exported before refine: was set is refined by the
   next build.

Only verified entries are exported. Every step writes atomically, so an
interrupted build (Ctrl-C, --timeout) resumes where it stopped.

Under a robot profile (the file's `robot:`) every study, measured figure
and check runs on it, the entry records the profile (provenance `robot:`,
as a study's export) and its header the robot's name and cot_total; the
verification records hold the profile and the MFPT settings (only when
set: a library without them keeps its records). A gain file in OUT_DIR
that the library did not write (no 'library' provenance) counts as the
speed's entry: it is never overwritten, and its neighbours start from it.
"""
from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from walktune.config import write_text_atomic
from walktune.controller.gains import Gains
from walktune.controller.gains_io import gain_file_text
from walktune.errors import ConfigError
from walktune.library.entry import load_entry
from walktune.library.mfpt import MFPT_FIGURES, mfpt_line
from walktune.library.records import read_record
from walktune.library.refine import done_by, header_line, refine_entry
from walktune.library.spec import LibrarySpec, speed_label
from walktune.library.verify import CheckResult, SimulatorChecks, check_push_margin, measure, starts_verdict
from walktune.tuning.results import best_trials, is_feasible, load_study, trial_gains
from walktune.tuning.spec import load_study_spec
from walktune.tuning.study import run_study, walktune_version

__all__ = ["SpeedOutcome", "build_library", "entry_header", "entry_path", "export_entry", "load_status"]

log = logging.getLogger(__name__)


@dataclass
class SpeedOutcome:
    """What the build did for one speed: speed (m/s), status ('exported',
    'already exported', 'no verified candidate', 'no feasible trial',
    'waiting for neighbour', 'timeout'), study name, COMPLETE trials,
    feasible trials, candidates [{trial, cot, checks: [CheckResult as dict]}],
    the entry file (or None), elapsed s, warm-start source, refine: what
    this run's refine stage did to the entry ('' when it did not run)."""

    speed: float
    status: str
    study: str = ""
    trials: int = 0
    feasible: int = 0
    candidates: list[dict[str, Any]] = field(default_factory=list)
    entry: str | None = None
    elapsed: float = 0.0
    warm_from: str = ""
    refine: str = ""


def entry_path(lib: LibrarySpec, speed: float) -> Path:
    return lib.out_dir / f"{speed_label(speed)}.yaml"


def _fmt(x: Any, digits: int = 4) -> str:
    return "-" if x is None else (f"{x:.{digits}g}" if isinstance(x, float) else str(x))


def entry_header(speed: float, actuation: str, figures: dict[str, Any], checks: Sequence[CheckResult],
                 command: str, refine: dict[str, Any] | None = None, robot: str | None = None) -> str:
    """The comment block at the top of an entry: its measured figures (with
    cot_total and the robot's name under a robot profile, and the MFPT
    check's figures when it ran) and the command that made it."""
    per = figures["per_start"]
    speeds = ", ".join(f"{name} {_fmt(p['speed'])}" for name, p in per.items())
    world = "" if robot is None else f" on robot {robot}"
    total = "" if robot is None else f", cot_total {_fmt(figures.get('cot_total'))}"
    lines = [
        f"walktune speed library: {speed:.2f} m/s in `{actuation}`{world}. Measured by `walktune library`",
        f"(re-measured by tests/{'test_library_robot.py' if robot else 'test_library.py'} within 1 %): speed (m/s)"
        f" {speeds};",
        (f"cot_positive {_fmt(figures['cot_positive'])}{total}, cot_elements {_fmt(figures['cot_elements'])},"
        f" double support {_fmt(figures['double_support'])} (means over the starts);"),
        (f"floquet_max {_fmt(figures['floquet_max'])}; push margins (0.2 s at mid-stance) forward"
        f" {_fmt(figures['push_forward'])} N, backward {_fmt(figures['push_backward'])} N;"),
        f"worst |torque| {_fmt(figures['peak_torque'])} N m.",
    ]
    mfpt = next((c for c in checks if c.name == "mfpt"), None)
    if mfpt is not None:
        lines.append(f"{mfpt_line(dict(mfpt.figures))}.")
    lines += [f"check {c.name}: {c.summary}" for c in checks]
    if refine is not None:
        lines.append(header_line(refine))
    lines.append(f"made by: {command}")
    return "".join(f"# {line}\n" for line in lines)


def export_entry(lib: LibrarySpec, speed: float, gains: Any, figures: dict[str, Any], checks: Sequence[CheckResult],
                 *, study: str, trial: int, command: str, refine: dict[str, Any] | None = None) -> Path:
    """Write OUT_DIR/vX.XX.yaml atomically: the header, then the gain file
    with provenance (study, trial, and under 'library' the same figures;
    refine: the refine stage's record, `walktune.library.refine`)."""
    path = entry_path(lib, speed)
    mfpt = next((c for c in checks if c.name == "mfpt"), None)
    if mfpt is not None:  # the MFPT check's estimate beside the measured figures
        figures = {**figures, **{k: mfpt.figures.get(k) for k in MFPT_FIGURES}}
    provenance: dict[str, Any] = {
        "study": study, "trial": trial, "storage": lib.storage, "library_file": lib.source,
        "walktune_version": walktune_version(),
        "library": {"speed": float(speed), "actuation": lib.actuation, "speed_tol": lib.speed_tol,
                    "figures": figures, "checks": [asdict(c) for c in checks], "command": command},
    }
    robot = None if lib.robot is None else lib.robot.name
    if lib.robot is not None:  # as a study's export records it (`walktune export`): the whole profile
        provenance["robot"] = json.loads(json.dumps(lib.robot.to_dict()))
        provenance["library"]["robot"] = robot
    if refine is not None:
        provenance["library"]["refine"] = {k: v for k, v in refine.items() if k != "start"}
    named = replace(gains, name=f"speed_library_{speed_label(speed)}",
                    description=f"walktune speed library entry for {speed:.2f} m/s in {lib.actuation}")
    text = gain_file_text(named, provenance=provenance, source=os.fspath(path))
    write_text_atomic(path, entry_header(speed, lib.actuation, figures, checks, command, refine, robot) + text)
    return path


def _refine_stage(lib: LibrarySpec, speed: float, checks: Any, rollout: Any, command: str, refiner: Any) -> str:
    """Run the refine stage on the exported entry of `speed` and export
    its outcome (the refined gains, or the entry as it was, with the
    record); returns the record's reason."""
    path = entry_path(lib, speed)
    scenarios = lib.study_spec(speed, path).scenarios  # the speed's scenarios, without touching its study file
    outcome = refine_entry(lib, speed, entry=path, checks=checks, scenarios=scenarios, refiner=refiner,
                           rollout=rollout, command=command)
    _, provenance = Gains.load_with_provenance(path)
    meta = provenance["library"]
    export_entry(lib, speed, outcome.gains, outcome.figures, outcome.checks, study=provenance.get("study", ""),
                 trial=provenance.get("trial", -1), command=meta["command"], refine=outcome.record)
    return outcome.record["reason"]


def _best_trial(study: Any) -> Any | None:
    best, _ = best_trials(study)
    return best[0] if best else None


def _warm_start(lib: LibrarySpec, speed: float) -> tuple[Path | None, str]:
    """(the warm-start gain file of `speed`, where it came from) or (None, why not)."""
    warm = lib.work_dir / "warm" / f"{speed_label(speed)}.yaml"
    if warm.is_file():
        _, provenance = Gains.load_with_provenance(warm)
        return warm, str(provenance.get("warm_from", "?"))
    neighbour = lib.neighbour(speed)
    own = lib.base_gains_of(speed)
    if own is not None:
        gains, source = Gains.from_yaml(own), f"per_speed base gains {own}"
    elif neighbour is None:
        gains, source = Gains.from_yaml(lib.template["base_gains"]), f"base gains {lib.template['base_gains']}"
    elif entry_path(lib, neighbour).is_file():
        gains, source = load_entry(entry_path(lib, neighbour))[0], f"entry {entry_path(lib, neighbour)}"
    else:
        try:
            study = load_study(lib.study_name(neighbour), lib.storage)
        except ConfigError:
            return None, f"the neighbour {neighbour:.2f} m/s has no study yet"
        trial = _best_trial(study)
        if trial is None:
            return None, f"the neighbour {neighbour:.2f} m/s has no trial yet"
        gains, source = trial_gains(study, trial), f"study {study.study_name} trial {trial.number}"
    gains.to_yaml(warm, provenance={"warm_from": source, "speed": float(speed)})
    return warm, source


def _candidates(study: Any, n: int) -> list[Any]:
    # imported here: it loads Optuna, which only this needs (start-up speed)
    from optuna.trial import TrialState

    seen, out = set(), []
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    for t in sorted((t for t in done if is_feasible(t)), key=lambda t: (t.values[0], t.number)):
        key = tuple(sorted((k, round(v, 9)) for k, v in t.params.items()))
        if key not in seen:
            seen.add(key)
            out.append(t)
    return out[:n]


def _per_start_ok(trial: Any, speed: float, tol: float) -> CheckResult:
    rows = trial.user_attrs.get("scenarios", [])
    return starts_verdict({r["name"]: r for r in rows}, speed=speed, tol=tol)


def _margin_check(lib: LibrarySpec, speed: float, study: Any, trial: Any, rollout: Any) -> CheckResult | None:
    """per_speed's min_push_margin on one candidate (None when not asked):
    both push margins of the gait of the first start, as the entry's header
    gives them (`measure`), at least min_push_margin N. Recorded in
    WORK_DIR/verified/vX.XX/trialN.margin.json."""
    need = lib.min_push_margin(speed)
    if need is None:
        return None
    record = lib.work_dir / "verified" / speed_label(speed) / f"trial{trial.number}.margin.json"
    if record.is_file():
        stored = read_record(record, what="push-margin record", required=("check",))
        if stored.get("min_push_margin") == need:
            return CheckResult(**stored["check"])

    spec = load_study_spec(lib.work_dir / "studies" / f"{speed_label(speed)}.yaml")
    result = check_push_margin(trial_gains(study, trial), spec.scenarios[0], need, actuation=lib.actuation,
                               rollout=rollout)
    write_text_atomic(record, json.dumps({"trial": trial.number, "min_push_margin": need, "check": asdict(result)},
                                         indent=1))
    return result


def _verify(lib: LibrarySpec, speed: float, study: Any, trial: Any, checks: Any,
            rollout: Any = None) -> list[CheckResult]:
    """The checks of one candidate, read from its record when a previous build ran them."""
    starts = _per_start_ok(trial, speed, lib.speed_tol)
    margin = _margin_check(lib, speed, study, trial, rollout) if starts.passed else None
    if margin is not None and not margin.passed:
        return [starts, margin]
    extra = [] if margin is None else [margin]

    record = lib.work_dir / "verified" / speed_label(speed) / f"trial{trial.number}.json"
    # the settings the checks ran with: a record made with other settings is run again
    settings = {"speed_tol": lib.speed_tol, "pushes": asdict(lib.pushes), "model_error": asdict(lib.model_error),
                "checks": type(checks).__name__}
    if lib.mfpt is not None:  # only then: the records of a library without them stay valid
        settings["mfpt"] = asdict(lib.mfpt)
    if lib.robot is not None:
        settings["robot"] = lib.robot.to_dict()
    if record.is_file():
        stored = read_record(record, what="verification record", required=("checks",))
        if stored.get("settings") == settings:
            stored_checks = [CheckResult(**c) for c in stored["checks"]]
            return stored_checks[:1] + extra + stored_checks[1:]
    results = [starts]
    if results[0].passed:
        results += checks.run(trial_gains(study, trial))
    write_text_atomic(record, json.dumps({"trial": trial.number, "settings": settings,
                                          "checks": [asdict(c) for c in results]}, indent=1))
    return results[:1] + extra + results[1:]


def _check_candidates(lib: LibrarySpec, speed: float, spec: Any, study: Any, cands: Sequence[Any], checks: Any,
                      rollout: Any, out: SpeedOutcome, start: float, timeout: float | None, command: str,
                      refiner: Any) -> bool:
    """Check `cands` cheapest first (each candidate's checks run once: a
    recorded outcome is read back); export the first that passes, refine
    it when asked, and say whether one did. out.candidates gets each
    candidate's checks; out.status becomes 'exported' or 'timeout'."""
    out.candidates = []
    for trial in cands:
        if timeout is not None and time.monotonic() - start > timeout:
            out.status = "timeout"
            return False
        results = _verify(lib, speed, study, trial, checks, rollout)
        out.candidates.append({"trial": trial.number, "cot": trial.values[0], "checks": [asdict(c) for c in results]})
        if all(c.passed for c in results):
            gains = trial_gains(study, trial)
            figures = measure(gains, spec.scenarios, actuation=spec.actuation, rollout=rollout)
            path = export_entry(lib, speed, gains, figures, results, study=spec.name, trial=trial.number,
                                command=command)
            out.status, out.entry = "exported", os.fspath(path)
            if lib.refine_of(speed) is not None and (timeout is None or time.monotonic() - start < timeout):
                out.refine = _refine_stage(lib, speed, checks, rollout, command, refiner)
            return True
    return False


def build_library(lib: LibrarySpec, *, speeds: Sequence[float] | None = None, workers: int = 1,
                  timeout: float | None = None, progress: bool = True, rollout: Any = None, checks: Any = None,
                  command: str = "walktune library", refiner: Any = None,
                  on_outcome: Callable[[SpeedOutcome], None] | None = None) -> list[SpeedOutcome]:
    """Build or resume the library (module docstring); returns one outcome per speed.

    speeds: a subset of the library's (default: all), built in the library's
    order; timeout: s for the whole build (no new study or check starts
    after it); rollout: the rollout function of the studies and
    measurements (None: the simulator); checks: an object whose
    run(gains) -> [CheckResult] does the expensive checks (None:
    `SimulatorChecks` of the file's verify: section); refiner: the refine
    stage's optimiser (None: `walktune.library.refine.optimize_refiner`);
    on_outcome: called with each speed's outcome as soon as that speed is
    done (the CLI prints it then, so a long build shows each speed, and an
    interrupted one the speeds it finished).
    """
    if checks is None:
        checks = SimulatorChecks(lib.pushes, lib.model_error, lib.actuation, workers, robot=lib.robot,
                                 robot_ref=lib.robot_ref, mfpt=lib.mfpt)
    wanted = lib.speeds if speeds is None else [v for v in lib.speeds if any(abs(v - s) < 1e-9 for s in speeds)]
    start = time.monotonic()
    outcomes: list[SpeedOutcome] = []
    for speed in wanted:
        if outcomes and on_outcome is not None:
            on_outcome(outcomes[-1])
        t0 = time.monotonic()
        remaining = None if timeout is None else timeout - (t0 - start)
        out = SpeedOutcome(speed, "timeout", lib.study_name(speed))
        outcomes.append(out)
        if entry_path(lib, speed).is_file():
            out.status, out.entry = "already exported", os.fspath(entry_path(lib, speed))
            if not done_by(load_entry(entry_path(lib, speed))[1], lib, speed) and (remaining is None or remaining > 0):
                out.refine = _refine_stage(lib, speed, checks, rollout, command, refiner)
                out.elapsed = time.monotonic() - t0
                _save_status(lib, out)
            continue
        if remaining is not None and remaining <= 0:
            continue
        warm, out.warm_from = _warm_start(lib, speed)
        if warm is None:
            out.status = "waiting for neighbour"
            continue
        spec = load_study_spec(lib.study_file(speed, warm, from_entry=out.warm_from.startswith("entry ")))
        limit = lib.max_trials_of(speed, spec.n_trials)
        target, n_checked = spec.n_trials, 0
        while True:  # a round: the study to `target` trials, then the next candidates' checks
            remaining = None if timeout is None else timeout - (time.monotonic() - start)
            if remaining is not None and remaining <= 0:
                out.status = "timeout"
                break
            run = run_study(spec, n_trials=target, workers=workers, timeout=remaining, progress=progress,
                            rollout=rollout)
            study = load_study(spec.name, lib.storage)
            out.trials = run.n_complete
            cands = _candidates(study, 10 ** 9)
            out.feasible = len(cands)
            if run.interrupted:
                raise KeyboardInterrupt
            if run.n_complete < target:  # timeout inside the study: resume later
                out.status = "timeout"
                break
            out.status = "no feasible trial" if not cands else "no verified candidate"
            n_checked += lib.candidates_of(speed)
            if _check_candidates(lib, speed, spec, study, cands[:n_checked], checks, rollout, out, start, timeout,
                                 command, refiner) or out.status == "timeout" or target >= limit:
                break
            target = min(limit, target + spec.n_trials)
            log.info("%.2f m/s: nothing verified; the study runs on to %d trials (max_trials %d)", speed, target,
                     limit)
        out.elapsed = time.monotonic() - t0
        _save_status(lib, out)
    if outcomes and on_outcome is not None:
        on_outcome(outcomes[-1])
    return outcomes


def _save_status(lib: LibrarySpec, out: SpeedOutcome) -> None:
    write_text_atomic(lib.work_dir / "status" / f"{speed_label(out.speed)}.json", json.dumps(asdict(out), indent=1))


def load_status(lib: LibrarySpec) -> dict[float, dict[str, Any]]:
    """{speed: the last recorded SpeedOutcome (as a dict)} of the build's speeds."""
    out = {}
    for speed in lib.speeds:
        path = lib.work_dir / "status" / f"{speed_label(speed)}.json"
        if path.is_file():
            record = read_record(path, what="status record", required=("speed", "status"))
            try:
                SpeedOutcome(**record)
            except TypeError:
                unknown = sorted(set(record) - set(SpeedOutcome.__dataclass_fields__))
                raise ConfigError(f"{path}: a damaged status record (unknown key {unknown[0]!r}); delete it, the"
                                  " next `walktune library` run writes it again") from None
            out[speed] = {**asdict(SpeedOutcome(speed=speed, status="")), **record}
    return out

