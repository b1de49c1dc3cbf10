"""The speed-library file (studies/speed_library.yaml): one study per target speed.

Layout: a study file (`walktune.tuning.spec`) without `name:`-per-speed,
`n_trials` and `constraints.target_speed`, plus::

    name: speed_library               # per-speed studies are NAME_v0.81, ...
    speeds: [0.6, 0.7, 0.81, ...]     # m/s, target speeds
    first_speed: 0.81                 # m/s: built first, from base_gains; the
                                      # others from their neighbour towards it
    speed_tol: 0.03                   # m/s: every start within +-tol (the
                                      # study's target_speed constraint on the
                                      # mean |v - target|; each start is
                                      # checked again before export)
    trials_per_speed: 48              # COMPLETE trials of each speed's study
    trials_from_entry: 60             # ... of a speed started from its
                                      # neighbour's verified entry (optional;
                                      # default trials_per_speed)
    max_trials: 240                   # optional (default: no extension): a
                                      # speed whose checks verify no candidate
                                      # runs on, its trial count more at a time,
                                      # up to max_trials COMPLETE trials
    work_dir: results/library         # generated study files, warm starts,
                                      # storage, verification records
                                      # (relative to the working directory)
    out_dir: ../configs/gains/speeds  # verified entries (relative to THIS file)
    per_speed:                        # optional, per target speed: its study's
      0.81: {sampler: {sigma0: 0.03}, trials: 120, max_trials: 120, candidates: 15, min_push_margin: 370,
             constraints: {push_margin: {min: 370}}, base_gains: start.yaml}
                                      # sampler options (over the shared
                                      # sampler:), COMPLETE trials, the most
                                      # it may run on to, candidates
                                      # checked (per round), a push margin (N, both
                                      # ways, from the first start) that a
                                      # candidate must reach (checked first),
                                      # study constraints (each over the shared
                                      # one of its name; not target_speed), and
                                      # the warm start (a gain file relative to
                                      # THIS file's folder) instead of base_gains
                                      # or the neighbour's result
    refine:                           # optional (false or absent: off): each
      rounds: 2                       # exported entry refined by `walktune
      max_iter: 10                    # optimize` (rounds x max_iter IPOPT
      space: study                    # iterations; study: space:'s gains, or
      trust: 0.2                      # all) within +-trust of its values,
      trust_deg: 3                    # angles +-trust_deg, at its speed in a
      speed_tol: 0.02                 # band (default speed_tol); initial:,
                                      # max_time: too; kept only if cheaper and
                                      # passing every check (`walktune.library.refine`);
                                      # per_speed's refine: false / {...} overrides it
    verify:                           # the expensive checks, on the best
      candidates: 3                   # feasible trials, cheapest check first
      pushes: {force: 200, duration: 0.2, sim_duration: 25, window: 10}
      model_error: {draws: 100, sigma: 0.1, seed: 0, walked_min: 90, duration: 10, initial: fig4}
      mfpt: {episodes: 20, max_steps: 100, terrain: "rough:sigma=0.01,corr=0.3", seed: 0}
                                      # optional (absent: not run): the mean
                                      # first-passage time of episodes on
                                      # randomised draws (`walktune.library.mfpt`)
    robot: human_scale                # optional: a robot profile (a packaged name
                                      # or a file relative to THIS file's folder)
                                      # for every stage: the studies (and their
                                      # families), the measured figures, the
                                      # checks; refine: is refused with it

The study of speed v is the template with ``name: NAME_vX.XX``,
``n_trials: trials_per_speed`` (or trials_from_entry, or per_speed's trials),
its per_speed sampler options over the shared ones, ``base_gains:`` its warm-start file and
``constraints.target_speed: {value: v, tol: speed_tol}`` with its per_speed
constraints over the shared ones (`LibrarySpec.study_data`); it is
validated from that mapping by `walktune.tuning.spec.study_spec_from_mapping`
(`LibrarySpec.study_spec`: every field exactly as for `walktune tune`, the
errors naming the library file), and written to WORK_DIR/studies/vX.XX.yaml
for the build. The library's own fields are declared in
`walktune.library.schema` (the tables of docs/file-formats.md).
"""
from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from walktune.config import Fields, dump_yaml, load_initial_states, load_yaml, resolve_gains_path, write_text_atomic
from walktune.errors import ConfigError
from walktune.library.refine_settings import parse_refine
from walktune.library.schema import LIBRARY, MFPT_CHECK, MODEL_ERROR_CHECK, PER_SPEED, PUSH_CHECK, STUDY_KEYS, VERIFY
from walktune.plant.variant import Actuation
from walktune.robot import load_robot
from walktune.robustness.episodes import episode_problem
from walktune.tuning.spec import StudySpec, robot_reference, study_spec_from_mapping

__all__ = ["LibrarySpec", "MfptCheck", "ModelErrorCheck", "PushCheck", "load_library_spec", "speed_label"]


def speed_label(speed: float) -> str:
    """'v0.81' for 0.81 m/s (the file stem of an entry)."""
    return f"v{speed:.2f}"


@dataclass(frozen=True)
class PushCheck:
    """The Fig. 11 pushes: +-force N for duration s on the torso, at the
    paper's times (5.1 s from fig5, 4.0 s from fig4, 5.8 s from fig6); runs
    of sim_duration s, recovered when periodic over the last window s
    (`walktune.stability.criteria.recovery`)."""

    force: float = PUSH_CHECK.default("force")
    duration: float = PUSH_CHECK.default("duration")
    sim_duration: float = PUSH_CHECK.default("sim_duration")
    window: float = PUSH_CHECK.default("window")


@dataclass(frozen=True)
class ModelErrorCheck:
    """The Fig. 12 model error: `draws` seeded draws of sigma (relative) on M
    and A of eq. (15), runs of duration s from `initial`; passes with at
    least walked_min walking."""

    draws: int = MODEL_ERROR_CHECK.default("draws")
    sigma: float = MODEL_ERROR_CHECK.default("sigma")
    seed: int = MODEL_ERROR_CHECK.default("seed")
    walked_min: int = MODEL_ERROR_CHECK.default("walked_min")
    duration: float = MODEL_ERROR_CHECK.default("duration")
    initial: str = MODEL_ERROR_CHECK.default("initial")


@dataclass(frozen=True)
class MfptCheck:
    """The mean first-passage time (Byl & Tedrake 2009): `episodes` episodes
    from a walking start settled from `initial`, each on its own draw of
    `terrain` (a terrain spec, `walktune.ground.terrain`) until it falls or
    has taken max_steps steps (`walktune.robustness.episodes`, seed `seed`);
    workers: processes (None: the build's --workers); min_lower95: steps,
    the least one-sided 95 % lower bound of the MFPT that passes (None:
    measured and recorded, always passing)."""

    episodes: int = MFPT_CHECK.default("episodes")
    max_steps: int = MFPT_CHECK.default("max_steps")
    terrain: str = MFPT_CHECK.default("terrain")
    seed: int = MFPT_CHECK.default("seed")
    initial: str = MFPT_CHECK.default("initial")
    workers: int | None = MFPT_CHECK.default("workers")
    min_lower95: float | None = MFPT_CHECK.default("min_lower95")


@dataclass(frozen=True)
class LibrarySpec:
    """A validated speed-library file (module docstring). template: the
    study mapping shared by every speed (base_gains resolved to an absolute
    path); speeds: m/s, in build order (first_speed first, then by distance
    from it)."""

    name: str
    source: str
    template: dict[str, Any] = field(repr=False)
    speeds: tuple[float, ...]
    first_speed: float
    speed_tol: float
    trials_per_speed: int
    work_dir: Path
    out_dir: Path
    candidates: int
    pushes: PushCheck
    model_error: ModelErrorCheck
    trials_from_entry: int | None = None
    #: the most COMPLETE trials a speed's study runs on to while no candidate verifies (None: no extension)
    max_trials: int | None = None
    #: {speed: {"sampler": {...}, "trials": int, "candidates": int, "min_push_margin": N}} (per_speed:, validated)
    per_speed: dict[float, dict[str, Any]] = field(default_factory=dict, repr=False)
    #: the keys of per_speed: as the file writes them (0.81, "0.81", ...), in the file's order
    per_speed_labels: tuple[Any, ...] = field(default=(), repr=False)
    #: the refine: block (`walktune.library.refine_settings.RefineSettings`), None when off
    refine: Any = None
    #: the robot profile of every stage (`walktune.robot.RobotProfile`), None: the paper's world
    robot: Any = None
    #: robot: as the episodes load it: the packaged name, or the profile file's absolute path
    robot_ref: str | None = None
    #: the verify.mfpt check, None when the file has none
    mfpt: MfptCheck | None = None

    @property
    def actuation(self) -> Actuation:
        return Actuation(self.template.get("actuation", Actuation.JOINTS))

    @property
    def storage(self) -> str:
        return os.fspath(self.work_dir / "library.log")

    def study_name(self, speed: float) -> str:
        return f"{self.name}_{speed_label(speed)}"

    def neighbour(self, speed: float) -> float | None:
        """The speed whose result warm-starts `speed`: the nearest one between
        it and first_speed (None for first_speed itself)."""
        if speed == self.first_speed:
            return None
        lo, hi = sorted((self.first_speed, speed))
        return min((s for s in self.speeds if lo <= s <= hi and s != speed), key=lambda s: abs(s - speed))

    def trials(self, *, from_entry: bool, speed: float | None = None) -> int:
        """COMPLETE trials of a speed's study: per_speed's trials when given,
        else trials_from_entry for a speed started from a verified entry,
        else trials_per_speed."""
        if speed is not None and "trials" in self._override(speed):
            return int(self._override(speed)["trials"])
        if from_entry and self.trials_from_entry is not None:
            return self.trials_from_entry
        return self.trials_per_speed

    def max_trials_of(self, speed: float, first: int) -> int:
        """The most COMPLETE trials the study of `speed` runs on to (in steps of
        `first`, its trial count) while its checks verify no candidate:
        per_speed's max_trials, else the file's, never below `first`."""
        value = self._override(speed).get("max_trials", self.max_trials)
        return first if value is None else max(first, int(value))

    def candidates_of(self, speed: float) -> int:
        """Candidates checked at `speed`: per_speed's candidates, else verify's."""
        return int(self._override(speed).get("candidates", self.candidates))

    def min_push_margin(self, speed: float) -> float | None:
        """N: the push margin both ways a candidate at `speed` must reach (per_speed's), or None."""
        value = self._override(speed).get("min_push_margin")
        return None if value is None else float(value)

    def refine_of(self, speed: float) -> Any:
        """The refine stage's settings at `speed` (per_speed's refine: over the
        file's), a `walktune.library.refine_settings.RefineSettings`, or None (off)."""
        return self._override(speed).get("refine", self.refine)

    def constraint_max(self, speed: float, metric: str) -> float | None:
        """The `max:` of the study constraint `metric` at `speed` (per_speed's over the file's), or None."""
        cons = {**(self.template.get("constraints") or {}), **self._override(speed).get("constraints", {})}
        value = (cons.get(metric) or {}).get("max")
        return None if value is None else float(value)

    def base_gains_of(self, speed: float) -> str | None:
        """The warm-start gain file that per_speed gives `speed` (resolved against the library file's folder), or None."""
        return self._override(speed).get("base_gains")

    def _override(self, speed: float) -> dict[str, Any]:
        return next((v for k, v in self.per_speed.items() if abs(k - speed) < 1e-9), {})

    def study_data(self, speed: float, base_gains: str | os.PathLike, *, from_entry: bool = False) -> dict[str, Any]:
        """The study of `speed` in the study file's layout (module docstring),
        started from `base_gains` (a neighbour's verified entry when from_entry)."""
        data = copy.deepcopy(self.template)
        constraints = dict(data.pop("constraints", None) or {})
        study: dict[str, Any] = {"name": self.study_name(speed)}
        study.update(data)
        study["base_gains"] = os.fspath(Path(base_gains).resolve())
        study["n_trials"] = self.trials(from_entry=from_entry, speed=speed)
        if "sampler" in self._override(speed):
            study["sampler"] = {**(study.get("sampler") or {}), **self._override(speed)["sampler"]}
        study["storage"] = self.storage
        constraints.update(copy.deepcopy(self._override(speed).get("constraints", {})))
        study["constraints"] = {"target_speed": {"value": float(speed), "tol": self.speed_tol}, **constraints}
        return study

    def study_spec(self, speed: float, base_gains: str | os.PathLike, *, from_entry: bool = False) -> StudySpec:
        """The validated study of `speed` (`study_data`), without writing it:
        errors name the library file (a per_speed constraint by its place in it)."""
        data = self.study_data(speed, base_gains, from_entry=from_entry)
        try:
            return study_spec_from_mapping(data, source=self.source)
        except ConfigError as exc:
            text = str(exc)
            key = next((k for k in self._override(speed).get("constraints", {})
                        if text.startswith(f"{self.source}: constraints.{k}")), None)
            if key is None:
                raise
            label = next(k for k in self.per_speed_labels if abs(float(k) - speed) < 1e-9)
            raise ConfigError(text.replace(f"{self.source}: constraints.",
                                           f"{self.source}: per_speed.{label}.constraints.", 1)) from None

    def study_file(self, speed: float, base_gains: str | os.PathLike, folder: str | os.PathLike | None = None,
                   *, from_entry: bool = False) -> Path:
        """Write (atomically) and return the study file of `speed` (`study_data`) in
        `folder` (default WORK_DIR/studies)."""
        study = self.study_data(speed, base_gains, from_entry=from_entry)
        path = Path(folder if folder is not None else self.work_dir / "studies") / f"{speed_label(speed)}.yaml"
        text = (f"# Generated by `walktune library {self.source}` for {speed:.2f} m/s; do not edit.\n"
                + dump_yaml(study))
        if not path.is_file() or path.read_text() != text:
            write_text_atomic(path, text)
        return path


def _speeds(top: Fields) -> tuple[float, ...]:
    speeds = LIBRARY.get(top, "speeds")
    if not speeds:
        raise top.error("speeds", "empty; give target speeds in m/s, e.g. [0.7, 0.81, 0.9]")
    if len({round(v, 2) for v in speeds}) != len(speeds):
        raise top.error("speeds", "two speeds round to the same 0.01 m/s (entries are named v0.81, ...)", speeds)
    return speeds


def _sub(fields: Fields, schema: Any, key: str) -> Fields:
    """The sub-mapping `key` of `fields` (a field of `schema`), empty when absent."""
    value = schema.get(fields, key)
    return value if value is not None else Fields({}, fields.source, fields.path(key))


def _gain_file(given: str, option: str, source: str) -> Path:
    """A base_gains value: a gain file relative to the library file's folder, or a packaged set by name."""
    return resolve_gains_path(given, option=option, folder=Path(source).parent)


def _per_speed(top: Fields, speeds: tuple[float, ...], speed_tol: float, refine: Any, *,
               trials: int) -> dict[float, dict[str, Any]]:
    """The validated per_speed: mapping {speed: {"sampler": {...}, "trials": int, ...}}
    (base_gains resolved against the library file's folder; constraints
    checked again through the study of that speed, `load_library_spec`)."""
    table = LIBRARY.get(top, "per_speed")
    out: dict[float, dict[str, Any]] = {}
    for key in table or ():
        name = f"per_speed.{key}"
        try:
            speed = float(key)
        except (TypeError, ValueError):
            speed = None
        if speed is None or not any(abs(speed - s) < 1e-9 for s in speeds):
            raise top.error(name, f"not one of speeds {list(speeds)}", key)
        raw = table.raw(key)
        if not isinstance(raw, dict) or not raw:
            raise top.error(name, f"expected a mapping with {':, '.join(PER_SPEED.keys)}:", raw)
        entry = table.mapping(key)
        PER_SPEED.check(entry)
        value = copy.deepcopy(raw)
        for count in ("trials", "max_trials", "candidates", "min_push_margin", "sampler"):
            PER_SPEED.get(entry, count)
        if "constraints" in value:
            cons = PER_SPEED.get(entry, "constraints")
            if not cons.data:
                raise entry.error("constraints", "expected a mapping {METRIC: {min: a}, ...}", cons.data)
            if "target_speed" in cons:
                raise cons.error("target_speed", "set by the library for each speed (use speed_tol:)")
        if "base_gains" in value:
            given = PER_SPEED.get(entry, "base_gains")
            if not given:
                raise entry.error("base_gains", "expected a gain file path", given)
            resolved = os.fspath(_gain_file(given, f"{top.source}: {entry.path('base_gains')}", top.source))
            if not Path(resolved).is_file():
                raise entry.error("base_gains", f"file not found (looked for {resolved})", given)
            value["base_gains"] = resolved
        if "max_trials" in value:  # the most this speed runs on to: not below the trials it starts with
            own = value.get("trials", trials)
            if value["max_trials"] < own:
                what = f"{name}.trials" if "trials" in value else "trials_per_speed"
                raise entry.error("max_trials", f"below {what} ({own}): give at least {own}, or leave it"
                                                " out", value["max_trials"])
        if "refine" in value:  # false: off at this speed; true or a mapping: over the file's refine:
            value["refine"] = parse_refine(value["refine"], source=top.source, where=f"{name}.refine",
                                           speed_tol=speed_tol, base=refine)
        out[speed] = value
    return out


def load_library_spec(path: str | os.PathLike) -> LibrarySpec:
    """Read and validate a speed-library file (module docstring): a one-line
    ConfigError naming the file and field for any bad key or value. The
    first speed's study (and every per_speed one) is built and validated at
    once (with base_gains), without writing it."""
    source = os.fspath(path)
    raw = load_yaml(path)
    top = Fields(raw, source)
    LIBRARY.check(top)
    name = LIBRARY.get(top, "name")
    speeds = _speeds(top)
    first = LIBRARY.get(top, "first_speed", default=speeds[0])
    if first not in speeds:
        raise top.error("first_speed", f"must be one of speeds {list(speeds)}", first)
    tol = LIBRARY.get(top, "speed_tol")
    trials = LIBRARY.get(top, "trials_per_speed")
    from_entry = LIBRARY.get(top, "trials_from_entry", default=trials)
    max_trials = LIBRARY.get(top, "max_trials")
    if max_trials is not None and max_trials < trials:
        raise top.error("max_trials", f"below trials_per_speed ({trials}): max_trials is the most COMPLETE trials"
                                      f" a speed's study runs on to; give at least {trials}, or leave it out",
                        max_trials)
    cons = LIBRARY.get(top, "constraints")
    if cons is not None and "target_speed" in cons:
        raise top.error("constraints.target_speed", "set by the library for each speed (use speed_tol:)")
    template = {k: copy.deepcopy(raw[k]) for k in STUDY_KEYS if k in raw}
    base = Path(LIBRARY.get(top, "base_gains"))
    robot_ref = _robot_ref(top, template)
    template["base_gains"] = os.fspath(_gain_file(os.fspath(base), f"{source}: base_gains", source))
    if not Path(template["base_gains"]).is_file():
        raise top.error("base_gains", f"file not found (looked for {template['base_gains']})", str(base))
    out = Path(LIBRARY.get(top, "out_dir"))
    out_dir = out if out.is_absolute() else Path(os.path.normpath(Path(source).parent / out))
    verify = _sub(top, LIBRARY, "verify")
    candidates = VERIFY.read(verify)["candidates"]
    pf = _sub(verify, VERIFY, "pushes")
    pushes = PushCheck(**PUSH_CHECK.read(pf))
    if pushes.window > pushes.sim_duration - 5.8 - pushes.duration:
        raise pf.error("window", f"must end after the last push (at most {pushes.sim_duration - 6.0:g} s)",
                       pushes.window)
    mf = _sub(verify, VERIFY, "model_error")
    MODEL_ERROR_CHECK.check(mf)
    checks = {key: MODEL_ERROR_CHECK.get(mf, key) for key in MODEL_ERROR_CHECK.keys if key != "initial"}
    if not 1 <= checks["walked_min"] <= checks["draws"]:
        raise mf.error("walked_min", f"must be in [1, draws = {checks['draws']}]", checks["walked_min"])
    model_error = ModelErrorCheck(**checks, initial=MODEL_ERROR_CHECK.get(mf, "initial",
                                                                          choices=tuple(load_initial_states())))
    mfpt = _mfpt(verify)
    order = tuple(sorted(speeds, key=lambda v: (abs(v - first), v)))
    refine = parse_refine(LIBRARY.get(top, "refine"), source=source, where="refine", speed_tol=tol)
    per_speed = _per_speed(top, speeds, tol, refine, trials=trials)
    spec = LibrarySpec(name=name, source=source, template=template, speeds=order, first_speed=first,
                       speed_tol=tol, trials_per_speed=trials, work_dir=Path(LIBRARY.get(top, "work_dir")),
                       out_dir=out_dir, candidates=candidates, pushes=pushes, model_error=model_error,
                       trials_from_entry=from_entry, max_trials=max_trials, per_speed=per_speed,
                       per_speed_labels=tuple(raw.get("per_speed") or ()), refine=refine, mfpt=mfpt)
    # the first speed's study and every per_speed one, validated as `walktune tune` would
    studies = {speed: spec.study_spec(speed, spec.base_gains_of(speed) or template["base_gains"])
               for speed in dict.fromkeys((first, *spec.per_speed))}
    study = studies[first]
    if study.multi_objective or study.objectives[0].metric != "cot" or study.directions[0] != "minimize":
        raise top.error("objectives", "the library minimizes cot (cot_positive): give [{minimize: cot}]")
    if study.robot is None:  # absent, or the paper's world: exactly as without robot:
        return spec
    _refine_on_robot(top, spec, raw.get("robot"))
    problem = study.robot.sampled_problem(model_error=True)  # every candidate's verify.model_error draws one
    if problem is not None:
        raise top.error("robot", f"verify.model_error: {problem}", raw.get("robot"))
    return replace(spec, robot=study.robot, robot_ref=robot_ref)


def _robot_ref(top: Fields, template: dict[str, Any]) -> str | None:
    """The library's robot: as every study and episode loads it (a profile
    file made absolute: the generated studies live elsewhere), written into
    `template`, and into each family of its scenarios that names none (a
    family naming another profile is an error: every check runs on one)."""
    given = LIBRARY.get(top, "robot")
    if given is None:
        return None
    ref = robot_reference(given, folder=Path(top.source).parent, source=top.source)
    try:  # the profile itself first: its error names robot:, not the families it is copied into
        profile = load_robot(ref)
    except ConfigError as exc:
        raise ConfigError(f"{top.source}: {exc}") from None
    template["robot"] = ref
    if profile.is_paper:  # the paper's world: the studies (and their families) as without robot:
        return None
    for i, item in enumerate(template.get("scenarios") or ()):
        family = item.get("family") if isinstance(item, dict) else None
        if not isinstance(family, dict):
            continue
        own = family.get("robot")
        if own is not None and own != given and own != ref:
            raise top.error(f"scenarios.{i}.family.robot", f"not the library's robot {given!r}: every stage runs"
                                                          " on the library's profile (leave it out)", own)
        family["robot"] = ref  # a profile file: absolute, as the generated study files elsewhere read it
    return ref


def _refine_on_robot(top: Fields, spec: LibrarySpec, given: Any) -> None:
    """refine: (the file's or a per_speed one) refused under a robot profile, in one line."""
    why = (f"not with robot {given!r}: the refine stage runs `walktune optimize`, whose compiled model has no"
           " robot actuators (it refuses a profile); set refine: false")
    if spec.refine is not None:
        raise top.error("refine", why, top.raw("refine"))
    for label in spec.per_speed_labels:
        if spec.per_speed[float(label)].get("refine") is not None:
            raise top.error(f"per_speed.{label}.refine", why, top.raw("per_speed")[label]["refine"])


def _mfpt(verify: Fields) -> MfptCheck | None:
    """verify.mfpt (None when absent), its terrain spec and initial state checked."""
    if VERIFY.get(verify, "mfpt") is None:
        return None
    mf = _sub(verify, VERIFY, "mfpt")
    MFPT_CHECK.check(mf)
    values = {k: MFPT_CHECK.get(mf, k) for k in MFPT_CHECK.keys if k != "initial"}
    problem = episode_problem(terrain=values["terrain"], robot=None)
    if problem is not None:
        raise mf.error("terrain", problem.rsplit(f"{values['terrain']!r}: ", 1)[-1], values["terrain"])
    return MfptCheck(**values, initial=MFPT_CHECK.get(mf, "initial", choices=tuple(load_initial_states())))
