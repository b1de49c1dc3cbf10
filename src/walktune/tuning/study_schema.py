"""The study file's schema as data (studies/*.yaml; the layout: `walktune.tuning.spec`).

One `walktune.config.schema.Schema` per mapping of the file: the top level,
a scenario, a scenario's push, a scenario's family and its push, the
target_speed constraint, a metric constraint with the model-error screen's
options. The reader (`walktune.tuning.spec`) checks every mapping's keys and
reads every value through these rows, so a bad key or value is a one-line
error naming the file, the field and the value; what involves several
fields (a push before the end of its scenario, a terrain beside a slope)
stays with the reader. The tables of docs/file-formats.md are made from
them.
"""
from __future__ import annotations

from walktune.config.schema import REQUIRED, Field, Kind, Schema
from walktune.plant.variant import Actuation
from walktune.sim.run_length import MAX_DURATION

__all__ = ["CONSTRAINT", "FAMILY", "FAMILY_PUSH", "PUSH", "SAMPLERS", "SCENARIO", "SCREEN_KEYS", "STABILITY_METHODS",
           "STUDY", "TARGET_SPEED"]

#: Sampler names of a study file.
SAMPLERS = ("tpe", "nsga2", "cmaes", "random", "pycma")
_ACTUATIONS = tuple(a.value for a in Actuation)
_DURATION_HINT = "the longest simulated run, `walktune.sim.run_length`"
#: The Jacobians of the stability scores (`walktune.stability.scores.METHODS`, checked equal by the tests:
#: importing it here would load the stability stack with every study file).
STABILITY_METHODS = ("fd", "exact", "exact_quick")

#: The top level of a study file.
STUDY = Schema("study file", (
    Field("name", Kind.TEXT, default=REQUIRED, doc="the study's name in its storage (letters, digits, _ - .)"),
    Field("description", Kind.TEXT, default="", doc="free text"),
    Field("base_gains", Kind.TEXT, default=REQUIRED,
          doc="a packaged gain set by name (table2), or a gain file relative to the study file's folder"),
    Field("actuation", Kind.TEXT, default=Actuation.JOINTS.value, choices=_ACTUATIONS,
          doc="the actuation every scenario runs under unless it gives its own"),
    Field("robot", Kind.TEXT, nullable=True,
          doc="a robot profile (walktune.robot): a packaged name or a file relative to the study file's folder"),
    Field("seed", Kind.WHOLE, lo=0, default=0, doc="the sampler's seed"),
    Field("n_trials", Kind.WHOLE, lo=1, default=REQUIRED, doc="finished trials wanted in all"),
    Field("sampler", Kind.ANY, default="tpe", expect="text or mapping",
          doc=f"{', '.join(SAMPLERS)}, or {{name: NAME, OPTION: VALUE}} (walktune.tuning.sampler_options)"),
    Field("storage", Kind.TEXT, nullable=True, expect="a URL (sqlite:///FILE.db) or a path ending in .log",
          doc="where the trials are stored; null: results/studies.log"),
    Field("space", Kind.MAPPING, default=REQUIRED, doc="the gains to vary: {GAIN: {low, high, log}} (the space table)"),
    Field("scenarios", Kind.LIST, default=REQUIRED, doc="the runs every trial is scored on (the scenario table)"),
    Field("objectives", Kind.ANY, default=REQUIRED, expect="mapping or list",
          doc="one or more {minimize: METRIC} / {maximize: METRIC} (several: a Pareto front)"),
    Field("constraints", Kind.MAPPING, nullable=True,
          doc="{target_speed: {value, tol}, METRIC: {min, max}}: feasible when all hold"),
    Field("stability_method", Kind.TEXT, default="fd", choices=STABILITY_METHODS,
          doc="the fixed point's Jacobian behind the stability scores (floquet_max, gsn, ...): fd, central "
              "differences; exact, the variational equations and saltation matrices (walktune.stability."
              "sensitivity; the paper's actuators only: not with a robot profile); exact_quick, exact with "
              "floquet_max alone from the DP of the trial's last strike when within 1e-3 of the fixed point, "
              "a symmetric trial's as the square of its step map's (floquet_max within 1e-3 of exact's; 1/3 to "
              "1/2 of its cost)"),
))

#: One entry of `scenarios:`.
SCENARIO = Schema("scenario", (
    Field("name", Kind.TEXT, default="", doc="its name in the results (default: made from the other fields)"),
    Field("initial", Kind.TEXT, default=REQUIRED, doc="a packaged initial state (fig4, fig5, fig6, ...)"),
    Field("duration", Kind.NUMBER, unit="s", lo=0.0, lo_strict=True, hi=MAX_DURATION, default=10.0,
          hint=_DURATION_HINT, doc="simulated time"),
    Field("slope", Kind.NUMBER, unit="deg", lo=-30.0, hi=30.0, default=0.0, doc="ground slope (or give the terrain slope:DEG)"),
    Field("pushes", Kind.LIST, default=[], doc="pushes on the torso, [{at, duration, force}] (the push table)"),
    Field("actuation", Kind.TEXT, choices=_ACTUATIONS, doc="this scenario's actuation (default: the study's)"),
    Field("terrain", Kind.TEXT, default="", doc="a terrain spec: slope:DEG, steps:H@X,..., rough:... (docs/ground.md)"),
    Field("family", Kind.MAPPING, doc="a randomised family of episodes (the family table)"),
    Field("friction", Kind.NUMBER, unit="1", lo=0.0, lo_strict=True, nullable=True,
          doc="the feet's Coulomb friction coefficient mu (null or .inf: no slip; default: the robot's friction_mu,"
              " else no slip; docs/ground.md)"),
))

#: One entry of a scenario's `pushes:`.
PUSH = Schema("push", (
    Field("at", Kind.NUMBER, unit="s", lo=0.0, default=REQUIRED, doc="start, before the end of the scenario"),
    Field("duration", Kind.NUMBER, unit="s", lo=0.0, lo_strict=True, default=REQUIRED, doc="how long it pushes"),
    Field("force", Kind.NUMBER, unit="N", default=REQUIRED, doc="horizontal force on the torso, + forward"),
))

#: A scenario's `family:` (`walktune.tuning.family`).
FAMILY = Schema("family", (
    Field("episodes", Kind.WHOLE, lo=1, default=REQUIRED, doc="episodes per trial"),
    Field("max_steps", Kind.WHOLE, lo=1, default=REQUIRED, doc="steps an episode walks at most (K)"),
    Field("seed", Kind.WHOLE, lo=0, default=0, doc="the family's own draws (the same for every trial)"),
    Field("terrain", Kind.TEXT, default="flat",
          doc="a terrain spec without its seed, e.g. rough:sigma=0.01,corr=0.2 (each episode its own draw)"),
    Field("robot", Kind.TEXT, doc="a robot profile (its sensor noise is drawn); default: the study's robot:"),
    Field("model_error", Kind.NUMBER, unit="1", lo=0.0, hi=1.0, default=0.0,
          doc="relative sigma of Fig. 12's model error (0: none)"),
    Field("push", Kind.MAPPING, doc="a push at a uniformly drawn time (the family push table)"),
    Field("early_stop", Kind.BOOL, default=False, doc="stop once a fall_rate max: / steps_walked min: cannot be met"),
))

#: A family's `push:`.
FAMILY_PUSH = Schema("family push", (
    Field("force", Kind.NUMBER, unit="N", default=REQUIRED, doc="horizontal force on the torso, + forward"),
    Field("duration", Kind.NUMBER, unit="s", lo=0.0, lo_strict=True, default=0.2, doc="how long it pushes"),
    Field("window", Kind.NUMBERS, unit="s", lo=0.0, length=2, default=REQUIRED,
          doc="[earliest, latest] start, drawn uniformly"),
))

#: `constraints.target_speed`.
TARGET_SPEED = Schema("target_speed constraint", (
    Field("value", Kind.NUMBER, unit="m/s", lo=0.0, default=REQUIRED, doc="the speed wanted"),
    Field("tol", Kind.NUMBER, unit="m/s", lo=0.0, default=REQUIRED,
          doc="feasible when the mean over the scenarios of |v - value| is at most tol"),
))

#: `constraints.METRIC` (the screen's options only for model_error).
CONSTRAINT = Schema("metric constraint", (
    Field("min", Kind.NUMBER, doc="feasible when METRIC >= min"),
    Field("max", Kind.NUMBER, doc="feasible when METRIC <= max"),
    Field("draws", Kind.WHOLE, lo=1, doc="model_error only: draws of the screen"),
    Field("seed", Kind.WHOLE, lo=0, doc="model_error only: the screen's seed"),
    Field("duration", Kind.NUMBER, unit="s", lo=1e-3, hi=MAX_DURATION, doc="model_error only: each run"),
    Field("sigma", Kind.NUMBER, unit="1", lo=0.0, doc="model_error only: relative sigma of the draws"),
    Field("early_stop", Kind.BOOL, doc="model_error only: stop the draws once min cannot be reached (needs min)"),
))
#: The options of the model_error constraint's screen (`walktune.tuning.model_error_score`).
SCREEN_KEYS = ("draws", "seed", "duration", "sigma", "early_stop")
