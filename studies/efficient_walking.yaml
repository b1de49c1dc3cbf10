# The main study of walktune: gains that walk the paper's gait
# physically. In `joints` mode (torques of eq. (15) at the six joints, a ground
# that cannot pull) Table II walks at only about 0.65 m/s with long double
# support; this study looks for the lowest positive mechanical cost of
# transport at the paper's 0.81 +- 0.05 m/s that still walks from all three of
# the paper's initial states and recovers from the +-200 N, 0.2 s pushes of
# Fig. 11 (at 4 s from fig4), on a limit cycle.
#
# Run (both cores; it resumes where it stopped):
#   walktune tune studies/efficient_walking.yaml --workers 2
# The same study with CMA-ES: studies/efficient_walking_cmaes.yaml.
name: efficient_walking
description: TPE; min cot_positive at 0.81 +- 0.05 m/s, walking from fig4/5/6 and recovering from +-200 N pushes
base_gains: table2                      # the packaged Table II (or a file, relative to this file's folder)
actuation: joints
seed: 2009
n_trials: 600
# constant_liar: parallel workers do not all try the same region at once.
sampler: {name: tpe, n_startup_trials: 40, multivariate: true, constant_liar: true}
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
  stride_spread: {max: 0.5}                # a limit cycle: mean change of the state between successive
                                           # heel strikes of the same leg over 5-10 s (Table II, ideal: 0.002)
