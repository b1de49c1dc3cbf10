# Second stage of the efficient-walking study (issue 4): CMA-ES started from
# the best gains of the first stage (studies/efficient_walking*.yaml, exported
# to configs/gains/tuned_efficient_stage1.yaml), with a smaller step and one
# more constraint: the gait must settle on a limit cycle (stability <= 0.5,
# the mean change of the state between successive right heel strikes over
# 5-10 s; Table II in the ideal mode has 0.003).
#
#   walktune tune studies/efficient_walking_refine.yaml --workers 2
name: efficient_walking_refine
description: pycma CMA-ES from the first stage's best (tuned_efficient_stage1.yaml); as efficient_walking, plus a limit cycle (stability <= 0.5)
base_gains: ../configs/gains/tuned_efficient_stage1.yaml   # the first stage's best (relative to this file)
actuation: joints
seed: 2009
n_trials: 600
# sigma0: initial step in the unit box; popsize: candidates per generation
# (evaluated by the --workers processes).
sampler: {name: pycma, sigma0: 0.08, popsize: 12}
space:                                         # Table II value in brackets
  k_d2@1: {low: 450, high: 1000}               # N m/rad  stance hip stiffness [700]
  b_d2@1: {low: 100, high: 600, log: true}     # N m s/rad stance hip damping [300]
  th_l@1: {low: 60, high: 76}                  # deg  stance thigh attraction [68]
  k_d2@2: {low: 20, high: 250, log: true}      # N m/rad  heel-off hip stiffness [70]
  th_l@2: {low: 110, high: 134}                # deg  heel-off / swing thigh attraction [122]
  k_d2@3: {low: 20, high: 250, log: true}      # N m/rad  swing hip stiffness [70]
  k_d3@1: {low: 10, high: 90, log: true}       # N m/rad  stance knee stiffness [30]
  b_d3@3: {low: 0.3, high: 5, log: true}       # N m s/rad swing knee damping [1]
  k_d4@1: {low: 5, high: 60, log: true}        # N m/rad  stance ankle stiffness [20]
  k_d4@2: {low: 5, high: 60, log: true}        # N m/rad  heel-off ankle stiffness [20]
  th_a@3: {low: 0, high: 20}                   # deg  swing ankle attraction [10]
  th_b:   {low: 82, high: 92}                  # deg  torso attraction [87.5]
scenarios:
  - {initial: fig4, duration: 10}
  - {initial: fig5, duration: 10}
  - {initial: fig6, duration: 10}
  - {initial: fig4, duration: 10, pushes: [{at: 4.0, duration: 0.2, force: 200}]}
  - {initial: fig4, duration: 10, pushes: [{at: 4.0, duration: 0.2, force: -200}]}
objectives:
  - minimize: cot
constraints:
  target_speed: {value: 0.81, tol: 0.05}   # m/s: mean of |v - 0.81| over the scenarios (a fall counts as 0 m/s)
  survival_time: {min: 1.0}                # every scenario walks the whole 10 s
  stability: {max: 0.5}                    # a limit cycle: spread of the state at successive right heel strikes
