"""The library's refine stage: an exported entry refined by `walktune optimize`, kept only if it still passes.

Each speed's search is warm-started from its neighbour's result
"and then refined by `walktune optimize`". Unconstrained gradient
refinement trades robustness for efficiency (the optimized_joints
gait, cot 0.1688, fails the library's model-error and push checks), so the
stage is local and checked:

1. Trust region: the gains of the library's `space:` (or `all`, the
   optimiser's own selection), each bounded to +-trust (relative) of the
   entry's value, angles to +-trust_deg, within the space's own bounds;
   written to WORK_DIR/refined/vX.XX.space.yaml, the `--space` of the
   equivalent `walktune optimize` command (its `--gains`: the entry as it
   was, copied to WORK_DIR/refined/vX.XX.start.yaml).
2. The optimiser (`walktune.optimize.refine`) from the entry's gains, at
   the entry's speed and speed band, `rounds` x `max_iter` IPOPT
   iterations; its result is recorded in WORK_DIR/refined/vX.XX.json at
   once, so a resumed build never runs it again.
3. The refined gains are measured (`verify.measure`) and checked in order,
   stopping at the first that fails: cost (cot_positive below the
   entry's), starts (every start walks within +-speed_tol), floquet_max
   (the library's constraint), push_margin (per_speed's
   min_push_margin), then the expensive checks (Fig. 11 pushes, Fig. 12
   model error). All pass: the refined gains replace the entry. Otherwise
   the entry stays as the study found it. Either way the entry's header
   and provenance say what was tried, with which settings, and why it
   was or was not taken.

The refiner is injectable (`walktune.testing.refiner` holds test doubles):
refiner(gains=, space_file=, speed=, speed_tol=, actuation=, initial=,
verify_initials=, settings=) -> RefinerResult.
"""
from __future__ import annotations

import json
import logging
import os
import shlex
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

import walktune as wt
from walktune.config import dump_yaml, gains_path, write_text_atomic
from walktune.controller.gain_names import is_angle
from walktune.controller.gains import Gains
from walktune.library.entry import load_entry
from walktune.library.records import read_record
from walktune.library.refine_settings import RefineSettings
from walktune.library.spec import speed_label
from walktune.library.verify import CheckResult, measure, push_margin_verdict, starts_verdict

__all__ = ["RefineOutcome", "RefinerResult", "done_by", "header_line", "optimize_refiner", "refine_entry",
           "trust_space"]

@dataclass(frozen=True)
class RefinerResult:
    """values: the refined entries {flat name: value} (flat units, degrees
    for angles), None when the optimiser verified nothing; summary: one
    line; info: plain numbers and text (IPOPT status, iterations, s, ...)."""

    values: dict[str, float] | None
    summary: str
    info: dict[str, Any]


#: refiner(gains=, space_file=, speed=, speed_tol=, actuation=, initial=, verify_initials=, settings=)
Refiner = Callable[..., RefinerResult]


@dataclass
class RefineOutcome:
    """What the stage did to one entry: accepted (the refined gains replace
    it), gains/figures/checks of the entry to export (refined or the
    original ones), record: the provenance block (settings, command,
    refiner, refined figures and checks, reason)."""

    accepted: bool
    gains: Any
    figures: dict[str, Any]
    checks: list[CheckResult]
    record: dict[str, Any]


def trust_space(gains: Any, *, settings: RefineSettings, space: dict[str, Any] | None) -> dict[str, dict[str, float]]:
    """{name: {low, high}}: each gain of `space` (the library's space:
    mapping, or None for the optimiser's `all` selection against Table II)
    bounded to value*(1 +- trust), angles value +- trust_deg, within that
    space's own bounds. Entries whose bounds collapse (a zero gain) are
    left out (fixed)."""
    if space is None:
        # imported here: it loads CasADi, which only this needs (start-up speed)
        from walktune.optimize.selection import select_all

        sel = select_all(start=gains, reference=Gains.from_yaml(gains_path("table2")))
        bounds = {n: (lo, hi) for n, lo, hi in zip(sel.names, sel.low, sel.high)}
    else:
        bounds = {n: (float(v["low"]), float(v["high"])) for n, v in space.items()}
    out = {}
    for name, (lo, hi) in bounds.items():
        v = float(gains.get(name))
        if is_angle(name):
            a, b = v - settings.trust_deg, v + settings.trust_deg
        else:
            a, b = v * (1 - settings.trust), v * (1 + settings.trust)
        a, b = max(a, lo), min(b, hi)
        if b - a > 1e-9 * max(1.0, abs(v)):
            out[name] = {"low": float(a), "high": float(b)}
    return out


def optimize_refiner(*, gains: Any, space_file: str, speed: float, speed_tol: float, actuation: str, initial: str,
                     verify_initials: Sequence[str], settings: RefineSettings) -> RefinerResult:
    """`walktune optimize` through its API (`walktune.optimize.refine.refine`):
    the selection of `space_file`, from `initial`, verified from it and
    `verify_initials` too."""
    # imported here: it loads CasADi, which only this needs (start-up speed)
    from walktune.optimize import StartGaitError, load_selection, refine
    from walktune.optimize.budget import Deadline, TimeBudgetExceeded

    log = logging.getLogger(__name__)
    table2 = Gains.from_yaml(gains_path("table2"))
    selection = load_selection(spec=space_file, start=gains, reference=table2)
    others = {n: np.asarray(wt.initial_state(n), float) for n in verify_initials if n != initial}

    def progress(it, f, viol):
        log.info("refine: iter %d objective %.6f violation %.3e", it, f, viol)

    try:
        res = refine(biped=wt.Biped.default(), gains=gains, selection=selection, actuation=actuation,
                     q0=np.asarray(wt.initial_state(initial), float), start_name=initial, speed=speed,
                     speed_tol=speed_tol, max_iter=settings.max_iter, rounds=settings.rounds,
                     deadline=Deadline.after(settings.max_time, label="refine.max_time"), verify_initials=others,
                     progress=progress)
    except StartGaitError as exc:
        return RefinerResult(None, f"the entry's gait from {initial} gives no stride to optimise: {exc}", {})
    except TimeBudgetExceeded as exc:  # the entry stands as it is
        return RefinerResult(None, str(exc), {})
    info = {"ipopt_status": res.status, "iterations": int(res.iterations), "seconds": float(res.seconds),
            "nlp_start_cot": float(res.nlp_start_cot), "nlp_cot": float(res.nlp_cot), "candidate": res.candidate,
            "floquet_max_nlp": float(res.floquet_max)}
    if "total" in res.timing:
        info["cpu_seconds"] = float(res.timing["total"][1])
    if not res.verified:
        why = "; ".join(res.verification.reasons) if res.verification is not None else "no candidate simulated"
        return RefinerResult(None, f"IPOPT {res.status} after {res.iterations} iterations; nothing verified ({why})",
                             info)
    verification, selected = res.verified_candidate()
    sim = verification.sim
    info.update(sim_cot_positive=float(sim["cot_positive"]), sim_speed=float(sim["speed"]))
    values = {n: float(v) for n, v in zip(selection.names, selected)}
    return RefinerResult(values, (f"IPOPT {res.status} after {res.iterations} iterations; verified {res.candidate}:"
                                  f" cot_positive {sim['cot_positive']:.4f} at {sim['speed']:.4f} m/s (from {initial})"),
                         info)


def _check(name: str, ok: bool, summary: str, **figures: Any) -> CheckResult:
    return CheckResult(name, bool(ok), summary, figures)


def _cheap_checks(lib: Any, speed: float, figures: dict[str, Any], entry_cot: float) -> list[CheckResult]:
    """cost, starts, floquet_max, push_margin from the refined gains' figures, stopping at the first failure."""
    out = []
    cot = figures.get("cot_positive")
    out.append(_check("cost", cot is not None and cot < entry_cot,
                      f"cot_positive {cot if cot is None else f'{cot:.4f}'} against the entry's {entry_cot:.4f}"
                      " (must be lower)", cot=cot, entry=entry_cot))
    if not out[-1].passed:
        return out
    out.append(starts_verdict(figures["per_start"], speed=speed, tol=lib.speed_tol))
    if not out[-1].passed:
        return out
    fq_max = lib.constraint_max(speed, "floquet_max")
    if fq_max is not None:
        fq = figures.get("floquet_max")
        out.append(_check("floquet_max", fq is not None and fq <= fq_max,
                          f"floquet_max {fq if fq is None else f'{fq:.3f}'} (<= {fq_max:g} needed)",
                          floquet_max=fq, max=fq_max))
        if not out[-1].passed:
            return out
    need = lib.min_push_margin(speed)
    if need is not None:
        out.append(push_margin_verdict(figures.get("push_forward") or 0.0, figures.get("push_backward") or 0.0,
                                       need))
    return out


def _command(lib: Any, speed: float, settings: RefineSettings, entry: str, space_file: str, initial: str,
             others: Sequence[str], speed_tol: float) -> str:
    """The `walktune optimize` command the stage's optimisation equals."""
    args = ["walktune", "optimize", "--gains", entry, "--initial", initial, "--actuation", lib.actuation,
            "--speed", f"{speed:g}", "--speed-tol", f"{speed_tol:g}", "--space", space_file,
            "--max-iter", str(settings.max_iter), "--rounds", str(settings.rounds)]
    if settings.max_time is not None:
        args += ["--max-time", f"{settings.max_time:g}"]
    if others:
        args += ["--verify-initials", ",".join(others)]
    return " ".join(shlex.quote(a) for a in args) + " --out REFINED.yaml"


def refine_entry(lib: Any, speed: float, *, entry: str | os.PathLike, checks: Any, scenarios: Sequence[Any],
                 refiner: Refiner | None = None, rollout: Any = None, command: str = "walktune library"
                 ) -> RefineOutcome:
    """The refine stage (module docstring) on the exported entry at `entry`
    of `speed`, with `lib.refine_of(speed)`'s settings. checks: the
    library's expensive checks (run(gains) -> [CheckResult]); scenarios: the
    speed's study scenarios (`measure`); refiner: default
    `optimize_refiner`. Reads and writes WORK_DIR/refined/vX.XX.json."""
    settings = lib.refine_of(speed)
    gains, meta = load_entry(entry)
    figures, entry_checks = meta["figures"], [CheckResult(**c) for c in meta["checks"]]
    folder = lib.work_dir / "refined"
    label = speed_label(speed)
    space = trust_space(gains, settings=settings, space=None if settings.space == "all" else lib.template["space"])
    space_file = folder / f"{label}.space.yaml"
    text = f"# the refine stage's trust region around {entry} (walktune library)\n" + dump_yaml({"space": space})
    if not space_file.is_file() or space_file.read_text() != text:
        write_text_atomic(space_file, text)
    initial = settings.initial or scenarios[0].initial
    others = [s.initial for s in scenarios if s.initial != initial]
    speed_tol = settings.band(lib.speed_tol)
    start = {n: float(gains.get(n)) for n in space}
    identity = {"settings": asdict(settings), "speed_tol": speed_tol, "start": start}
    path = folder / f"{label}.json"
    record = read_record(path, what="refine record") if path.is_file() else {}
    if {k: record.get(k) for k in identity} != identity:  # another entry or other settings: start again
        record = dict(identity)
    if record.get("checks_by") != type(checks).__name__:  # the refinement stands; its checks are run again
        record = {k: v for k, v in record.items() if k not in ("accepted", "figures", "checks", "reason")}
        record["checks_by"] = type(checks).__name__
    # the entry as it was before the stage (the --gains of its command; the entry itself may be replaced)
    start_file = folder / f"{label}.start.yaml"
    if "refiner" not in record or not start_file.is_file():
        write_text_atomic(start_file, Path(entry).read_text())
    record["command"] = _command(lib, speed, settings, os.fspath(start_file), os.fspath(space_file), initial, others,
                                 speed_tol)
    if "refiner" not in record:
        record["library_command"] = command  # the build that ran the optimiser
        res = (refiner or optimize_refiner)(gains=gains, space_file=os.fspath(space_file), speed=speed,
                                            speed_tol=speed_tol, actuation=lib.actuation, initial=initial,
                                            verify_initials=others, settings=settings)
        record["refiner"] = {"values": res.values, "summary": res.summary, "info": res.info}
        write_text_atomic(path, json.dumps(record, indent=1))
    if "accepted" not in record:
        values = record["refiner"]["values"]
        if values is None:
            record.update(accepted=False, figures=None, checks=[],
                          reason=f"not refined: the optimiser verified nothing ({record['refiner']['summary']})")
        else:
            refined = gains.with_values(values, source="walktune library refine")
            new_fig = measure(refined, scenarios, actuation=lib.actuation, rollout=rollout)
            results = _cheap_checks(lib, speed, new_fig, float(figures["cot_positive"]))
            if all(c.passed for c in results):
                results += checks.run(refined)
            failed = next((c for c in results if not c.passed), None)
            record.update(accepted=failed is None, figures=new_fig, checks=[asdict(c) for c in results],
                          reason=("accepted: every check passed and cot_positive "
                                  f"{figures['cot_positive']:.4f} -> {new_fig['cot_positive']:.4f}") if failed is None
                          else f"rejected: {failed.name}: {failed.summary}")
        write_text_atomic(path, json.dumps(record, indent=1))
    if record["accepted"]:
        refined = gains.with_values(record["refiner"]["values"], source="walktune library refine")
        kept = [CheckResult(**c) for c in record["checks"] if c["name"] != "cost"]
        return RefineOutcome(True, refined, record["figures"], kept, record)
    return RefineOutcome(False, gains, figures, entry_checks, record)


def header_line(record: dict[str, Any]) -> str:
    """The entry header's line about the refine stage."""
    s = record["settings"]
    how = (f"{s['rounds']} rounds x {s['max_iter']} IPOPT iterations, {len(record['start'])} gains ({s['space']})"
           f" within +-{s['trust'] * 100:g} % / +-{s['trust_deg']:g} deg, speed band +-{record['speed_tol']:g} m/s")
    return f"refine ({how}): {record['reason']}; as: {record['command']}"


def done_by(meta: dict[str, Any], lib: Any, speed: float) -> bool:
    """An entry (its 'library' provenance) already went through the refine
    stage with the library's current settings for `speed`."""
    settings = lib.refine_of(speed)
    done = meta.get("refine")
    if settings is None or not done:
        return settings is None
    return done.get("settings") == asdict(settings) and done.get("speed_tol") == settings.band(lib.speed_tol)
