"""The speed-library file's schema as data (studies/speed_library.yaml; the layout: `walktune.library.spec`).

One `walktune.config.schema.Schema` per mapping of the file: the top level
(the library's own fields and the study fields it shares with every speed's
study, `walktune.tuning.study_schema.STUDY`), a `per_speed:` entry, the
`verify:` block with its `pushes:`, `model_error:` and `mfpt:` checks, and the
`refine:` block. The readers (`walktune.library.spec`,
`walktune.library.refine_settings`) check every mapping's keys and read
every value through these rows; the defaults of `PushCheck`,
`ModelErrorCheck`, `MfptCheck` and `RefineSettings` are the ones declared here. The
tables of docs/file-formats.md are made from them.
"""
from __future__ import annotations

from walktune.config.schema import REQUIRED, Field, Kind, Schema
from walktune.sim.run_length import MAX_DURATION
from walktune.tuning.study_schema import STUDY

__all__ = ["LIBRARY", "MFPT_CHECK", "MODEL_ERROR_CHECK", "OWN_KEYS", "PER_SPEED", "PUSH_CHECK", "REFINE", "STUDY_KEYS", "VERIFY"]

#: The study fields of a library file, shared by the study of every speed.
STUDY_KEYS = ("description", "base_gains", "actuation", "seed", "sampler", "space", "scenarios", "objectives",
              "constraints", "robot")

_OWN = (
    Field("name", Kind.TEXT, default=REQUIRED, doc="the per-speed studies are NAME_v0.81, ..."),
    Field("speeds", Kind.NUMBERS, unit="m/s", lo=0.05, hi=3.0, expect="a speed in [0.05, 3] m/s",
          default=REQUIRED, doc="the target speeds"),
    Field("first_speed", Kind.NUMBER, unit="m/s",
          doc="built first, from base_gains (default: the first of speeds); the others from their neighbour"
              " towards it"),
    Field("speed_tol", Kind.NUMBER, unit="m/s", lo=0.0, default=0.03,
          doc="every start within +-speed_tol (the target_speed constraint of each speed's study)"),
    Field("trials_per_speed", Kind.WHOLE, lo=1, default=REQUIRED, doc="COMPLETE trials of each speed's study"),
    Field("trials_from_entry", Kind.WHOLE, lo=1,
          doc="COMPLETE trials of a speed started from its neighbour's entry (default: trials_per_speed)"),
    Field("max_trials", Kind.WHOLE, lo=1,
          doc="a speed that verifies no candidate runs on to this many COMPLETE trials (default: no extension)"),
    Field("work_dir", Kind.TEXT, default="results/library",
          doc="generated studies, warm starts, storage, records (relative to the working directory)"),
    Field("out_dir", Kind.TEXT, default="../configs/gains/speeds",
          doc="the verified entries (relative to the library file's folder)"),
    Field("per_speed", Kind.MAPPING, nullable=True, expect="a mapping {speed: {sampler: {...}, trials: N}}",
          doc="{SPEED: {...}}: one speed's own settings (the per_speed table)"),
    Field("verify", Kind.MAPPING, doc="the checks of the best feasible trials (the verify table)"),
    Field("refine", Kind.ANY, expect="bool or mapping", doc="false (default), true or a mapping: refine each entry by `walktune optimize --out DIR`"
                                  " (the refine table)"),
)
#: The library's own top-level fields.
OWN_KEYS = tuple(f.key for f in _OWN)

#: The top level of a speed-library file.
LIBRARY = Schema("speed-library file", _OWN + tuple(STUDY[k] for k in STUDY_KEYS))

#: One entry of `per_speed:` (keyed by one of speeds).
PER_SPEED = Schema("per_speed entry", (
    Field("sampler", Kind.MAPPING, expect="a mapping of sampler options", doc="options over the shared sampler:"),
    Field("trials", Kind.WHOLE, lo=1, doc="COMPLETE trials of this speed's study"),
    Field("max_trials", Kind.WHOLE, lo=1, doc="the most it may run on to"),
    Field("candidates", Kind.WHOLE, lo=1, doc="candidates checked per round"),
    Field("min_push_margin", Kind.NUMBER, unit="N", lo=0.0, hi=1e5, hi_strict=True,
          expect="a force in N, >= 0", doc="push margin, both ways, a candidate must reach (checked first)"),
    Field("constraints", Kind.MAPPING, expect="a mapping {METRIC: {min: a}, ...}",
          doc="study constraints over the shared ones of their names (not target_speed)"),
    Field("base_gains", Kind.TEXT, expect="a gain file path",
          doc="the warm start instead of base_gains or the neighbour's result (relative to the library file)"),
    Field("refine", Kind.ANY, expect="bool or mapping", doc="false, true or a mapping over the file's refine:"),
))

#: The `verify:` block.
VERIFY = Schema("verify block", (
    Field("candidates", Kind.WHOLE, lo=1, default=3, doc="best feasible trials checked, cheapest check first"),
    Field("pushes", Kind.MAPPING, doc="the Fig. 11 pushes (the pushes table)"),
    Field("model_error", Kind.MAPPING, doc="the Fig. 12 model error (the model_error table)"),
    Field("mfpt", Kind.MAPPING, nullable=True,
          doc="the mean first-passage time on randomised episodes (the mfpt table; default: not run)"),
))

#: `verify.pushes`: the Fig. 11 push check.
PUSH_CHECK = Schema("push check", (
    Field("force", Kind.NUMBER, unit="N", lo=0.0, default=200.0, doc="+-force on the torso"),
    Field("duration", Kind.NUMBER, unit="s", lo=1e-3, default=0.2, doc="how long it pushes"),
    Field("sim_duration", Kind.NUMBER, unit="s", lo=6.0, hi=MAX_DURATION, default=25.0, doc="each run"),
    Field("window", Kind.NUMBER, unit="s", lo=1.0, default=10.0,
          doc="recovered when periodic over the last window s (ends after the last push)"),
))

#: `verify.model_error`: the Fig. 12 model-error check.
MODEL_ERROR_CHECK = Schema("model-error check", (
    Field("draws", Kind.WHOLE, lo=0, default=100, doc="seeded draws of the model error"),
    Field("sigma", Kind.NUMBER, unit="1", lo=0.0, default=0.1, doc="relative sigma on M and A of eq. (15)"),
    Field("seed", Kind.WHOLE, lo=0, default=0, doc="the draws' seed"),
    Field("walked_min", Kind.WHOLE, lo=0, default=90, doc="passes with at least this many walking, in [1, draws]"),
    Field("duration", Kind.NUMBER, unit="s", lo=1.0, hi=MAX_DURATION, default=10.0, doc="each run"),
    Field("initial", Kind.TEXT, default="fig4", doc="the start state of the runs"),
))

#: `verify.mfpt`: the mean first-passage time check (`walktune.library.mfpt`).
MFPT_CHECK = Schema("mfpt check", (
    Field("episodes", Kind.WHOLE, lo=1, default=20, doc="episodes, each on its own draw"),
    Field("max_steps", Kind.WHOLE, lo=1, hi=100_000, default=100, doc="K: an episode ends at K steps (censored)"),
    Field("terrain", Kind.TEXT, default="flat",
          doc="a terrain spec without its seed, e.g. rough:sigma=0.01,corr=0.3 (each episode its own draw)"),
    Field("seed", Kind.WHOLE, lo=0, default=0, doc="the episodes' seed (episode i: SeedSequence(seed)'s child i)"),
    Field("initial", Kind.TEXT, default="fig4", doc="the walking start is the gait settled from this state"),
    Field("workers", Kind.WHOLE, lo=1, doc="processes for the episodes (default: the build's --workers)"),
    Field("min_lower95", Kind.NUMBER, unit="steps", lo=0.0,
          doc="passes with the MFPT's one-sided 95 % lower bound at least this (default: recorded, always passes)"),
))

#: The `refine:` block (`walktune.library.refine_settings`).
REFINE = Schema("refine block", (
    Field("rounds", Kind.WHOLE, lo=1, default=2, doc="rounds of `walktune optimize --out DIR`"),
    Field("max_iter", Kind.WHOLE, lo=1, default=10, doc="IPOPT iterations per round"),
    Field("trust", Kind.NUMBER, unit="1", lo=0.0, hi=1.0, lo_strict=True, hi_strict=True, default=0.2,
          expect="a fraction in (0, 1), e.g. 0.2 for +-20 %", doc="relative half-width of each gain's bounds"),
    Field("trust_deg", Kind.NUMBER, unit="deg", lo=0.0, hi=30.0, lo_strict=True, default=3.0,
          doc="the half-width for angles"),
    Field("space", Kind.TEXT, choices=("study", "all"), default="study",
          doc="study: the space:'s gains; all: `walktune optimize --space all --out DIR`"),
    Field("speed_tol", Kind.NUMBER, unit="m/s", lo=0.0, doc="the optimiser's speed band, within the library's"
                                                           " speed_tol (default: it)"),
    Field("initial", Kind.TEXT, doc="the optimiser's start state (default: the first scenario's)"),
    Field("max_time", Kind.NUMBER, unit="s", lo=0.0, lo_strict=True,
          doc="wall time for the whole refinement (default: no limit)"),
))
