"""A study as one self-contained HTML page (`walktune report`).

The page (`build_report`) shows the study's spec, sampler, trial counts,
feasible count and times (`facts`), Optuna's own plots with the infeasible
trials marked (`figures`), and for the best trial (or each trial of the
Pareto front) its changed gains, its metrics against the base gains on the
study's scenarios, its Floquet multipliers in the unit circle and its
animation (`trial`). plotly's JavaScript and the animation are embedded:
the page opens offline, from a single file.
"""
from walktune.report.page import REPORT_FILE, build_report, check_out_dir

__all__ = ["REPORT_FILE", "build_report", "check_out_dir"]
