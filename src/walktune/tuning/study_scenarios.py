"""The scenarios of a study file: what every trial is scored on.

Each entry of `scenarios:` is checked against `walktune.tuning.study_schema`
(SCENARIO, its PUSH entries, its FAMILY and the family's FAMILY_PUSH); the
checks that involve several fields or another file (a push before the end
of its scenario, a terrain spec, a slope beside a terrain or a family, a
friction beside a family (.inf read as no slip), a
family's robot profile, scenario names unique) are made here.
"""
from __future__ import annotations

import math
from typing import Any

from walktune.config import Fields
from walktune.ground import parse_terrain
from walktune.robot import load_robot
from walktune.robustness.episodes import episode_problem
from walktune.sim.result import Push
from walktune.tuning.evaluate import Scenario
from walktune.tuning.family import Family
from walktune.tuning.study_schema import FAMILY, FAMILY_PUSH, PUSH, SCENARIO

__all__ = ["read_family", "read_scenarios"]


def read_scenarios(top: Fields, initial_names: list[str]) -> tuple[Scenario, ...]:
    """The `scenarios:` of a study file's top level; `initial_names`: the packaged initial states."""
    items = top.sequence("scenarios")
    if not items:
        raise top.error("scenarios", "empty; give at least one scenario, e.g. [{initial: fig4, duration: 8}]")
    out = []
    names: set[str] = set()
    for i, item in enumerate(items):
        sc = Fields(item, top.source, top.path("scenarios") + f".{i}")
        SCENARIO.check(sc)
        initial = SCENARIO.get(sc, "initial", choices=tuple(initial_names))
        duration = SCENARIO.get(sc, "duration")
        slope = SCENARIO.get(sc, "slope")
        pushes = [_push(Fields(p, top.source, sc.path("pushes") + f".{j}"), duration)
                  for j, p in enumerate(SCENARIO.get(sc, "pushes"))]
        terrain = SCENARIO.get(sc, "terrain")
        if terrain:
            try:
                parse_terrain(terrain)
            except ValueError as exc:
                raise sc.error("terrain", str(exc).split(": ", 1)[-1], terrain) from None
            if slope:
                raise sc.error("terrain", f"give the slope as the terrain slope:DEG, not beside slope: {slope:g}",
                               terrain)
        family = read_family(SCENARIO.get(sc, "family")) if "family" in sc else None
        if family is not None and slope:
            raise sc.error("slope", "a scenario with a family walks on the family's terrain: give the family a"
                                    " terrain (slope:DEG) instead", slope)
        friction = _friction(sc)
        if family is not None and friction is not None:
            raise sc.error("friction", "a scenario with a family walks the family's episodes, which take no friction"
                                       " yet: give friction to a scenario without a family", sc.raw("friction"))
        scenario = Scenario(initial, duration, slope, tuple(pushes), SCENARIO.get(sc, "actuation"),
                            name=SCENARIO.get(sc, "name"), terrain=terrain, family=family, friction=friction)
        if scenario.name in names:
            raise sc.error("name", "another scenario has this name; give one a `name:`", scenario.name)
        names.add(scenario.name)
        out.append(scenario)
    return tuple(out)


def _friction(sc: Fields) -> float | None:
    """A scenario's `friction:` mu > 0 (null or .inf: math.inf, no slip), or None when not given (the robot
    profile's friction_mu)."""
    if "friction" not in sc:
        return None
    raw = sc.raw("friction")
    if raw is None or (isinstance(raw, float) and raw == math.inf):
        return math.inf
    return SCENARIO.get(sc, "friction")


def _push(pf: Fields, duration: float) -> Push:
    """One entry of a scenario's `pushes:`, starting before the scenario's end (`duration`, s)."""
    value = PUSH.read(pf)
    if value["at"] >= duration:
        raise pf.error("at", f"must be before the end of the scenario ({duration:g} s)", value["at"])
    return Push(t_start=value["at"], duration=value["duration"], fx=value["force"])


def read_family(ff: Fields) -> Family:
    """The validated `family:` of a scenario (`walktune.tuning.family`)."""
    value = FAMILY.read(ff)
    problem = episode_problem(terrain=value["terrain"], robot=value["robot"])
    if problem is not None:
        key = "terrain" if problem.startswith("terrain") else "robot"
        raise ff.error(key, problem.split(": ", 1)[1], value[key])
    if value["robot"] is not None and value["model_error"] > 0:
        problem = load_robot(value["robot"]).sampled_problem(model_error=True)
        if problem is not None:
            raise ff.error("model_error", f"robot = {value['robot']!r}: {problem}", value["model_error"])
    push: dict[str, Any] = {}
    if value["push"] is not None:
        pf = value["push"]
        pv = FAMILY_PUSH.read(pf)
        window = pv["window"]
        if window[1] < window[0]:
            raise pf.error("window", "expected [earliest, latest] start, s, earliest <= latest", list(window))
        push = {"push_force": pv["force"], "push_duration": pv["duration"], "push_window": window}
    return Family(episodes=value["episodes"], max_steps=value["max_steps"], seed=value["seed"],
                  terrain=value["terrain"], robot=value["robot"], model_error=value["model_error"],
                  early_stop=value["early_stop"], **push)
