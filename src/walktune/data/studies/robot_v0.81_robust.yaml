# A second, more robust round of the 0.81 m/s gait for the human_scale robot
# profile (configs/robots/human_scale.yaml), warm-started from the packaged
# robot_v0.81 (trial 624 of studies/robot_v0.81.yaml, whose record stays
# as it is). That study's family (3 episodes of 20 steps) was too small: its
# trials fit the draws, and robot_v0.81's MFPT on unseen rough ground
# (sigma 10 mm) is 60-240 steps (docs/robustness.md, "A gait for the
# human_scale robot").
#
# Here the objective is fall_rate (falls per attempted step) over a larger
# family: 8 episodes of 30 steps on rough ground of sigma 10 mm from the
# walking start, its own seed (11; robot_v0.81's round used 0), under
# human_scale. The constraints keep the gait: 0.81 +- 0.02 m/s, walking 10 s
# from fig4 and fig5, cot_positive at most 0.184 (Table II's c_mt), and
# fall_rate at most 0.0125 (3 falls in 240 steps; robot_v0.81 itself walks
# 201 steps with 2 falls, 0.0099, on this family), so that early_stop cuts a
# trial as soon as it falls more often than that.
#
# Hip-torque margin: robot_v0.81's hips work at their 113 N m limit 7-9 % of
# the walk; the stance hip stiffness k_d2@1 is searched below its first
# round's range (400-1200), with robot_v0.81's 743 inside: 400-850.
# sigma0 0.03: a local search around the warm start (first round 0.15).
#
# Note: a family takes its own `robot:`; the study's does not reach it.
# Without it (two earlier runs of this study, sigma0 0.08 and 0.03, 52 and
# 48 trials) the family's episodes ran with no profile, where nearly every
# sample has no walking start (fall_rate 1): those runs measured nothing.
#
# Result (80 trials, 1006 s; docs/robustness.md, "A second round"): four
# feasible, #48 fall-free on the family; on unseen draws (12 x 300 steps,
# sigma 10 mm, seed 7) #48 and #23 fall as often as robot_v0.81 (8.6e-3 and
# 8.3e-3 per step against 8.7e-3), #48 more often at 5 mm: nothing packaged.
#
# Run (it resumes where it stopped):
#   walktune tune studies/robot_v0.81_robust.yaml --workers 2 --storage results/robot_v0.81_robust3.log
name: robot_v0.81_robust
description: pycma CMA-ES under robot human_scale from robot_v0.81; min fall_rate on rough ground at 0.81 +- 0.02 m/s, cot <= 0.184
base_gains: robot_v0.81
actuation: joints
robot: human_scale
seed: 82
n_trials: 400
sampler: {name: pycma, sigma0: 0.03, popsize: 8}
space:                                         # start value (robot_v0.81) in brackets
  k_d1:   {low: 250, high: 1200, log: true}    # N m/rad  torso stiffness, every state [1065]
  b_d1:   {low: 20, high: 150, log: true}      # N m s/rad torso damping [99.3]
  th_b:   {low: 76, high: 90}                  # deg  torso attraction [79.2]
  k_d2@1: {low: 400, high: 850}                # N m/rad  stance hip stiffness [743]
  b_d2@1: {low: 100, high: 600, log: true}     # N m s/rad stance hip damping [152]
  th_l@1: {low: 62, high: 84}                  # deg  stance thigh attraction [78.4]
  k_d2@2: {low: 15, high: 250, log: true}      # N m/rad  heel-off hip stiffness [45.9]
  th_l@2: {low: 98, high: 130}                 # deg  heel-off thigh attraction [115.2]
  k_d2@3: {low: 20, high: 250, log: true}      # N m/rad  swing hip stiffness [77.0]
  th_l@3: {low: 108, high: 136}                # deg  swing thigh attraction [120.4]
  k_d3@1: {low: 10, high: 90, log: true}       # N m/rad  stance knee stiffness [61.4]
  b_d3@3: {low: 0.15, high: 5, log: true}      # N m s/rad swing knee damping [0.30]
  k_d4@1: {low: 3, high: 90, log: true}        # N m/rad  stance ankle stiffness [52.4]
  b_d4@1: {low: 2, high: 30, log: true}        # N m s/rad stance ankle damping [14.2]
  k_d4@2: {low: 3, high: 60, log: true}        # N m/rad  heel-off ankle stiffness [16.6]
  th_a@1: {low: -15, high: 10}                 # deg  stance ankle attraction [-9.8]
  th_a@2: {low: -15, high: 15}                 # deg  heel-off ankle attraction (push-off) [-7.8]
  th_a@3: {low: 5, high: 35}                   # deg  swing ankle attraction [25.1]
scenarios:
  - {initial: fig4, duration: 10}
  - {initial: fig5, duration: 10}
  - initial: fig4
    duration: 10
    family: {episodes: 8, max_steps: 30, seed: 11, terrain: 'rough:sigma=0.01,corr=0.2', robot: human_scale, early_stop: true}
objectives:
  - minimize: fall_rate
constraints:
  target_speed: {value: 0.81, tol: 0.02}   # m/s: mean of |v - 0.81| over the scenarios (a fall counts as 0 m/s)
  survival_time: {min: 1.0}                # every scenario walks the whole 10 s
  cot: {max: 0.184}                        # no dearer than Table II (c_mt 0.184)
  fall_rate: {max: 0.0125}                 # at most 3 falls in the 240 steps (early_stop cuts beyond)
