"""How long a gait walks when the world keeps disturbing it: the mean
first-passage time (MFPT, Byl & Tedrake 2009) on randomised ground, with a
randomised controller.

- `walktune.robustness.estimator`: the per-step fall rate and the MFPT of
  censored episodes, with exact 95 % bounds (pure numpy / scipy);
- `walktune.robustness.start`: where an episode starts (on the gait settled
  on flat ground, or at rest);
- `walktune.robustness.episodes`: one episode (a gain set walking on its own
  terrain draw and its own noise draw until it falls, stalls or reaches K
  steps), and many of them in worker processes;
- `walktune.robustness.precursors`: what precedes a fall, a rollout read
  step by step, and an episode walked with its rollouts kept
  (`bench/fall_precursors.py`);
- `walktune.robustness.report`: the report of a set of episodes (what
  `walktune robustness` prints) and the survival plot.

Nothing is imported here: a worker process that walks episodes needs neither
scipy nor matplotlib.
"""
__all__: list[str] = []
