# walktune's quick start: a small tuning study that finishes in about a
# minute on two cores (README: `walktune tune studies/quickstart.yaml
# --export results/quickstart/best_gains.yaml --compare-with configs/gains/table2.yaml`;
# measured with --workers 2 and compiled kernels on a shared 2-core machine:
# 29 s at load 8, 54 s at load 12, export and comparison included).
#
# It varies the three gains the paper names for the walking speed (Section
# IV-B): the stance hip stiffness k_d2 in state 1, the thigh attraction angle
# th_l in state 1 and the torso angle th_b, around the CMA-ES tuned gains
# (configs/gains/tuned_efficient.yaml: Table II itself walks from only one of
# the paper's starts in `joints`), and looks for the most efficient gait
# (lowest positive mechanical cost of transport) at the paper's 0.81 +- 0.05
# m/s that walks the whole 8 s from each of the paper's three starts (fig4,
# fig5, fig6) on a limit cycle (stride_spread <= 0.5, the bound of the main
# study). Its best trial is a gait that walks from all three starts.
name: quickstart
description: TPE over k_d2@1, th_l@1, th_b around tuned_efficient; min cot_positive at 0.81 m/s, walking from fig4/5/6
base_gains: tuned_efficient             # the packaged set (or a file, relative to this file's folder)
actuation: joints
seed: 1
n_trials: 48
sampler: {name: tpe, n_startup_trials: 12}
space:                              # tuned_efficient's value in brackets
  k_d2@1: {low: 740, high: 920}     # N m/rad (831; Table II: 700)
  th_l@1: {low: 68, high: 75}       # deg     (71.7; Table II: 68)
  th_b:   {low: 80, high: 85}       # deg     (82.5; Table II: 87.5)
scenarios:
  - {initial: fig4, duration: 8}
  - {initial: fig5, duration: 8}
  - {initial: fig6, duration: 8}
objectives:
  - minimize: cot
constraints:
  target_speed: {value: 0.81, tol: 0.05}   # m/s; the fig4 speed of the paper
  survival_time: {min: 1.0}                # walk the whole 8 s from every start
  stride_spread: {max: 0.5}                # a limit cycle (Table II, ideal: 0.002)
