# The trade-off between efficiency and push robustness at the
# paper's 0.81 m/s in `joints` (eq. (15) torques at the six joints, a ground
# that cannot pull). NSGA-II over a box around the CMA-ES best
# (configs/gains/tuned_efficient.yaml, cot_positive 0.186; each bound about
# +-5 % or +-1 deg of it: a wider box mostly falls), so that most of its few
# trials walk: minimize cot (mean cot_positive over the three starts)
# and maximize push_margin (the smaller of the largest forward and backward
# 0.2 s pushes at mid-stance from which the gait returns to its limit cycle,
# N; walktune.stability.margins), subject to walking 10 s from fig4, fig5 and
# fig6 within 0.03 m/s of 0.81 m/s on a limit cycle.
#
# Run (it resumes where it stopped), then draw the front:
#   walktune tune studies/pareto_cot_push.yaml --workers 1
#   walktune pareto studies/pareto_cot_push.yaml --out docs/library/pareto_cot_push.png \
#       --mark "Table II=configs/gains/table2.yaml@ideal" --mark "Table II=configs/gains/table2.yaml" \
#       --mark "CMA-ES best (tuned_efficient)=configs/gains/tuned_efficient.yaml"
name: pareto_cot_push
description: NSGA-II; min cot_positive, max push_margin at 0.81 +- 0.03 m/s in joints, walking from fig4/5/6
base_gains: tuned_efficient             # the packaged set (or a file, relative to this file's folder)
actuation: joints
seed: 10
n_trials: 48
sampler: {name: nsga2, population_size: 12}
storage: results/library/pareto.log          # relative to the working directory
space:                                         # tuned_efficient value in brackets
  k_d2@1: {low: 790, high: 870}                # N m/rad  stance hip stiffness [831]
  b_d2@1: {low: 260, high: 345, log: true}     # N m s/rad stance hip damping [300]
  th_l@1: {low: 70.7, high: 72.7}              # deg  stance thigh attraction [71.7]
  k_d2@2: {low: 35, high: 47, log: true}       # N m/rad  heel-off hip stiffness [40.6]
  th_l@2: {low: 110.1, high: 113.1}            # deg  heel-off / swing thigh attraction [111.6]
  k_d2@3: {low: 59, high: 78, log: true}       # N m/rad  swing hip stiffness [68]
  k_d3@1: {low: 21.5, high: 28.5, log: true}   # N m/rad  stance knee stiffness [24.7]
  b_d3@3: {low: 1.1, high: 1.45, log: true}    # N m s/rad swing knee damping [1.26]
  k_d4@1: {low: 7.5, high: 10, log: true}      # N m/rad  stance ankle stiffness [8.65]
  k_d4@2: {low: 10.5, high: 13.8, log: true}   # N m/rad  heel-off ankle stiffness [12.0]
  th_a@3: {low: 4.4, high: 7.4}                # deg  swing ankle attraction [5.9]
  th_b:   {low: 81.5, high: 83.5}              # deg  torso attraction [82.5]
scenarios:
  - {initial: fig4, duration: 10}
  - {initial: fig5, duration: 10}
  - {initial: fig6, duration: 10}
objectives:
  - minimize: cot
  - maximize: push_margin
constraints:
  target_speed: {value: 0.81, tol: 0.03}   # m/s: mean of |v - 0.81| over the three starts (a fall counts as 0 m/s)
  survival_time: {min: 1.0}                # every start walks the whole 10 s
  stride_spread: {max: 0.5}                # on a limit cycle
