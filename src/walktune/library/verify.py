"""The measured figures of a library entry and its expensive checks.

Everything here runs on the library's robot profile when it has one (the
scenarios' `Scenario.robot`, and the checks' `robot=`); the MFPT check is
`walktune.library.mfpt`.

- `measure`: the figures an exported entry's header gives, from one 10 s
  rollout per start of the study's scenarios (speed, cot_positive,
  cot_elements, double support, worst |torque|) plus the Floquet spectral
  radius and the forward and backward push margins of the gait of the first
  start (`walktune.tuning.evaluate.stability_of`). Re-running it on the
  exported file must give the same figures (tests/test_library.py).
- `check_pushes`: Fig. 11, the paper's six pushes (+-200 N, 0.2 s; at 5.1 s
  from fig5, 4.0 s from fig4, 5.8 s from fig6) on the candidate's gains,
  each judged against the same start unpushed
  (`walktune.experiments.pushes.push_case_runs`, `criteria.recovery`).
  About nine 25 s rollouts: the cheaper check, run first.
- `check_model_error`: Fig. 12, `draws` seeded draws of the model error of
  eq. (15) (`walktune.batch.model_draws.draw_models`, its PD rule), run
  in chunks; it stops as soon as more than draws - walked_min runs have
  fallen (the check cannot pass any more), so a failing candidate costs
  only its first falls.
"""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from walktune.batch.runner import run_batch
from walktune.config.fields import finite_or_none as _num
from walktune.errors import RolloutError
from walktune.experiments.gaits import GaitSpec
from walktune.library.check_result import CheckResult
from walktune.library.mfpt import check_mfpt
from walktune.library.spec import MfptCheck, ModelErrorCheck, PushCheck
from walktune.tuning.evaluate import run_scenario, stability_of
from walktune.tuning.model_error_score import model_error_tasks
from walktune.plant.variant import Actuation
from walktune.sim.status import Status

__all__ = ["FIGURES", "CheckResult", "SimulatorChecks", "check_model_error", "check_push_margin", "check_pushes",
           "measure", "push_margin_verdict", "starts_verdict"]

#: The figures of `measure`, with units (the header and the report use them).
FIGURES = {
    "speed": "m/s", "cot_positive": "", "cot_elements": "", "double_support": "", "peak_torque": "N m",
    "floquet_max": "", "push_forward": "N", "push_backward": "N", "cot_total": "",
}
#: The per-start figures of `measure` (from each start's rollout).
_PER_START = ("speed", "cot_positive", "cot_elements", "double_support", "peak_torque", "cot_total")
#: Draws run between two looks at the early-stop rule.
CHUNK = 10


def measure(gains: Any, scenarios: Sequence[Any], *, actuation: str, rollout: Any = None) -> dict[str, Any]:
    """The header figures of `gains` (module docstring): {'per_start': {name:
    {status, speed, cot_positive, cot_elements, double_support,
    peak_torque}}, 'walked': all starts walked, and the means over the
    starts of speed (m/s), cot_positive, cot_elements, double_support,
    cot_total (eq. (17)'s positive work plus a robot profile's copper losses
    and joint friction: cot_positive without one), the max of peak_torque
    (N m), floquet_max, push_forward, push_backward (N)}. The scenarios'
    robot profile (`Scenario.robot`) reaches every rollout and return map."""
    per, results = {}, []
    for sc in scenarios:
        row, result = run_scenario(gains, sc, actuation=Actuation(actuation), rollout=rollout)
        m = dict(result.metrics) if result is not None else {}
        per[sc.name] = {"status": row["status"], **{k: _num(m.get(k)) for k in _PER_START}}
        results.append((sc, row, result))
    walked = all(p["status"] == "walking" for p in per.values())
    out: dict[str, Any] = {"per_start": per, "walked": walked}
    for k in ("speed", "cot_positive", "cot_elements", "double_support", "cot_total"):
        vals = [p[k] for p in per.values() if p[k] is not None]
        out[k] = sum(vals) / len(vals) if vals and walked else None
    torques = [p["peak_torque"] for p in per.values() if p["peak_torque"] is not None]
    out["peak_torque"] = max(torques) if torques else None
    sc, row, result = results[0]
    stab = _stability(gains, sc, row, result, actuation=actuation, rollout=rollout,
                      names=["floquet_max", "push_margin"])
    for k in ("floquet_max", "push_forward", "push_backward"):
        out[k] = _num(stab.get(k))
    return out


def _stability(gains: Any, scenario: Any, row: Any, result: Any, *, actuation: str, rollout: Any,
               names: Sequence[str]) -> dict[str, Any]:
    """`walktune.tuning.evaluate.stability_of` the scores `names` of the gait
    of `scenario`'s rollout (row, result); a test double's stand-ins when
    `rollout` brings them."""
    return stability_of(gains, scenario, result, row, biped=None, actuation=scenario.actuation or actuation,
                        names=list(names), rollout=rollout)


def check_push_margin(gains: Any, scenario: Any, need: float, *, actuation: str, rollout: Any = None) -> CheckResult:
    """Both push margins (N; 0.2 s at mid-stance, `walktune.stability.margins`)
    of the gait of `scenario`'s rollout, as `measure` computes them for the
    header, at least `need` N."""
    row, result = run_scenario(gains, scenario, actuation=Actuation(actuation), rollout=rollout)
    stab = _stability(gains, scenario, row, result, actuation=actuation, rollout=rollout, names=["push_margin"])
    fwd, bwd = _num(stab.get("push_forward")), _num(stab.get("push_backward"))
    if fwd is None or bwd is None:  # no stable fixed point (or a fake rollout's single margin)
        fwd = bwd = _num(stab.get("push_margin")) or 0.0
    return push_margin_verdict(fwd, bwd, need)


def push_margin_verdict(forward: float, backward: float, need: float) -> CheckResult:
    """The push_margin check on measured margins (N): both at least `need` N."""
    summary = f"push margins {forward:.0f} / {backward:.0f} N (forward / backward; >= {need:g} N needed)"
    return CheckResult("push_margin", min(forward, backward) >= need, summary,
                       {"forward": forward, "backward": backward, "min": need})


def starts_verdict(per_start: Mapping[str, Mapping[str, Any]], *, speed: float, tol: float) -> CheckResult:
    """The starts check: every start ({name: {status, speed (m/s or None)}})
    walking within +-tol m/s of `speed`."""
    bad = [f"{name} {p.get('status')} {p.get('speed') or 0:.3f} m/s" for name, p in per_start.items()
           if p.get("status") != "walking" or p.get("speed") is None or abs(p["speed"] - speed) > tol]
    summary = (f"every start within +-{tol:g} m/s of {speed:.2f}" if not bad
               else f"outside +-{tol:g} m/s of {speed:.2f}: {', '.join(bad)}")
    return CheckResult("starts", not bad, summary, {})


def check_pushes(gains: Any, check: PushCheck, *, actuation: str, workers: int = 1, robot: Any = None) -> CheckResult:
    """Fig. 11's six pushes on `gains` (module docstring); robot: the
    `walktune.robot.RobotProfile` every run is on (None: the paper's world)."""
    # imported here: it loads CasADi, which only this needs (start-up speed)
    from walktune.experiments.pushes import paper_cases, push_case_runs

    starts = {"fast": "fig5", "normal": "fig4", "slow": "fig6"}
    specs = {k: GaitSpec(k, "Fig. 11", "table2", start, gain_set=gains, label=f"candidate from {start}",
                      robot=robot)
             for k, start in starts.items()}
    result = push_case_runs(paper_cases(check.force, check.duration), (actuation,), check.sim_duration, check.window,
                            workers=workers, specs=specs, keep="none")
    _raise_errors([*result.references.values(), *(r.summary for r in result.runs)], check="pushes")
    ok, total = result.recovered(actuation)
    failed = [f"{starts[r.case.gait]} {r.case.fx:+g} N @ {r.case.t:g} s ({r.recovery.reason})"
              for r in result.runs if not r.recovery.recovered]
    summary = f"{ok}/{total} pushes recovered" + (f"; not: {'; '.join(failed)}" if failed else "")
    return CheckResult("pushes", ok == total, summary, {"recovered": ok, "total": total})


#: Runs a list of model-error draws on gains: -> one bool (walked) per draw.
DrawRunner = Callable[[Any, Sequence[Any]], list[bool]]


def _draw_tasks(gains: Any, check: ModelErrorCheck, actuation: str, robot: Any = None) -> list:
    """The rollout tasks of the check's seeded draws (with the PD rule along
    the unperturbed run) on `robot` (None: the paper's world),
    `walktune.tuning.model_error_score.model_error_tasks`."""
    return model_error_tasks(gains, initial=check.initial, actuation=actuation, duration=check.duration,
                             draws=check.draws, sigma=check.sigma, seed=check.seed, robot=robot)


def _raise_errors(summaries: Sequence[Any], *, check: str) -> None:
    """RolloutError naming the first of `summaries` (batch `RolloutSummary`s) whose rollout raised (status
    'error'): an exception is not physics, never a fall that fails (or a walk that passes) a check, as
    the MFPT check (`walktune.library.mfpt`) and the tuning's model-error score say of theirs."""
    errors = [s for s in summaries if s.status == Status.ERROR]
    if errors:
        raise RolloutError(f"{check} check: {errors[0].label} raised: {errors[0].reason}")


def _simulate_draws(tasks: Sequence[Any], workers: int) -> list[bool]:
    summaries = run_batch(tasks, workers=workers, desc="model error")
    _raise_errors(summaries, check="model_error")
    return [s.walked for s in summaries]


def check_model_error(gains: Any, check: ModelErrorCheck, *, actuation: str, workers: int = 1,
                      run_draws: DrawRunner | None = None, draws: Sequence[Any] | None = None,
                      chunk: int = CHUNK, robot: Any = None) -> CheckResult:
    """Fig. 12 on `gains` with early stop (module docstring). run_draws and
    draws: injected for tests (default: the simulator, the seeded draws);
    robot: the `walktune.robot.RobotProfile` of the draws (None: the paper's world)."""
    if draws is None:
        draws = _draw_tasks(gains, check, actuation, robot)
    if run_draws is None:
        def run_draws(_gains, batch):
            return _simulate_draws(batch, workers)
    allowed = check.draws - check.walked_min  # falls the check can take
    walked = fell = run = 0
    for start in range(0, len(draws), chunk):
        batch = draws[start:start + chunk]
        outcome = run_draws(gains, batch)
        for ok in outcome:
            run += 1
            walked += bool(ok)
            fell += not ok
            if fell > allowed:
                break
        if fell > allowed:
            break
    passed = fell <= allowed and run == len(draws)
    if passed:
        summary = f"{walked}/{len(draws)} model-error draws walked (>= {check.walked_min} needed)"
    else:
        summary = (f"stopped after {run} of {len(draws)} draws: {fell} fell (at most {allowed} allowed),"
                   f" {walked} walked")
    return CheckResult("model_error", passed, summary,
                       {"walked": walked, "fell": fell, "run": run, "draws": len(draws), "sigma": check.sigma,
                        "seed": check.seed})


@dataclass(frozen=True)
class SimulatorChecks:
    """The checks the library runs, in order (cheapest first), on the
    simulator: pushes, model error, and the MFPT (`walktune.library.mfpt`)
    when the file has one. robot: the library's `walktune.robot.RobotProfile`
    (None: the paper's world); robot_ref: its name or file, as the episodes
    load it."""

    pushes: PushCheck
    model_error: ModelErrorCheck
    actuation: Actuation = Actuation.JOINTS
    workers: int = 1
    robot: Any = None
    robot_ref: str | None = None
    mfpt: MfptCheck | None = None

    def run(self, gains: Any) -> list[CheckResult]:
        """Each check in turn, stopping at the first that fails."""
        out = [check_pushes(gains, self.pushes, actuation=self.actuation, workers=self.workers, robot=self.robot)]
        if out[-1].passed:
            out.append(check_model_error(gains, self.model_error, actuation=self.actuation, workers=self.workers,
                                         robot=self.robot))
        if out[-1].passed and self.mfpt is not None:
            out.append(check_mfpt(gains, self.mfpt, actuation=self.actuation, robot=self.robot_ref,
                                  workers=self.workers))
        return out
