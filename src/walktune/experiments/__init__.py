"""The paper's experiments (Section IV-B of Braun & Goldfarb 2009), one module each.

- `speeds`: Table II at k_d2 = 600 / 700 / 800 (Figs. 4-9)
- `table3`: Table III's style (Fig. 10)
- `pushes`: push recovery (Fig. 11)
- `uncertainty`: a wrong model in eq. (15) (Fig. 12)
- `slopes`: +-5 degree slopes (Figs. 13-14)
- `speed_range`: the range of stable speeds over gain sweeps
- `figures`: the figures as PNG; `report`: REPORT.md and summary.json;
  `suite`: all of them (`walktune reproduce`)

Shared parts: `names` (the experiments in the report's order), `gaits`
(the paper's gaits), `runner` (rollouts as picklable tasks, the process
pool), `verdict` (a verdict against the paper's claim); what counts as
periodic, stable, recovered is `walktune.stability.criteria`.
Every experiment runs in both actuation modes ('ideal', 'joints') and
returns a typed result; none prints.
"""
