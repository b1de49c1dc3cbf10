# A fourth round of the 0.81 m/s gait for the human_scale robot profile
# (configs/robots/human_scale.yaml), warm-started from the GSN round's
# trial 13 (docs/robustness/robot_v0.81_gsn_trial13.yaml). It attacks the cause
# that precedes the falls on rough ground (docs/robustness.md, "A fourth
# round: the hips' torque headroom"): on flat ground the hip of the new
# stance leg sits at its 113 N m limit for about 0.10 s after every landing
# (robot_v0.81: 7-9 % of the walk); after a disturbance that saturation
# lasts 0.2-0.5 s, the torso is no longer held (it pitches to 67-69 deg
# instead of 73.7, or falls forwards to 0-20 deg), the next step is short
# (0.27-0.36 m against 0.75) and the gait stalls in double support on both
# toes or falls. The GSN round's trial 13, whose hips saturate 4-6 % of the
# walk, fell half as often.
#
# Objective: `saturated`, the largest per-joint saturated fraction of the
# time (the hips': knees and ankles do not saturate), averaged over the
# scenarios, on flat ground under the profile. Constraints keep the gait:
# 0.81 +- 0.02 m/s, walking 10 s from fig4 and fig5, cot_positive at most
# 0.184 (Table II's c_mt), and a screen on rough ground (4 episodes of 25
# steps, sigma 10 mm, seed 31: draws no earlier round and no measurement
# used) with at most 2 falls (fall_rate <= 0.021; early_stop cuts beyond).
#
# The same 18 gains as the GSN round (k_d2@1 at 400-1200), sigma0 0.05.
#
# Why trial 13 and not robot_v0.81: robot_v0.81 walks at 0.792 m/s, 0.018 m/s
# inside the band's 0.02, and is feasible here (saturated 0.0850, fall_rate
# 0.0122 on this family), but a first run from it (sigma0 0.08, 184 trials,
# 895 s, stopped) found one feasible trial (#59, saturated 0.0972, worse than
# its start): most samples fell below 0.79 m/s. Trial 13 walks at 0.814 m/s
# with its hips at the limit 4-6 % of the walk.
#
# Result (477 trials, 3305 s at load 4-6; docs/robustness.md, "A fourth round"): 152 feasible; the
# best, #464, has its hips at the limit 1.9 % of the walk (robot_v0.81 8.5 %), but on unseen draws
# (12 x 300 steps, sigma 10 mm, seed 7) it falls as often as robot_v0.81 (8.8e-3 against 8.6e-3 per
# step, MFPT 113.8 against 115.9), #451 (saturated 0.034) 8.0e-3, #10 (0.054) 7.9e-3 on seed 7 and
# twice robot_v0.81's rate on seed 9: the saturation on flat ground does not rank falls. Nothing packaged.
#
# Run (one worker, niced; it resumes where it stopped):
#   nice -n 5 walktune tune studies/robot_v0.81_headroom.yaml --workers 1 --storage results/robot_v0.81_headroom2.log --timeout 3300
name: robot_v0.81_headroom
description: pycma CMA-ES under robot human_scale from the GSN round's trial 13; min hip saturation at 0.81 +- 0.02 m/s, cot <= 0.184
base_gains: robot_v0.81_headroom_start.yaml   # the GSN round's trial 13 (as docs/robustness/robot_v0.81_gsn_trial13.yaml), relative to this file's folder
actuation: joints
robot: human_scale
seed: 84
n_trials: 600
sampler: {name: pycma, sigma0: 0.05, popsize: 10}
space:                                         # robot_v0.81's value in brackets
  k_d1:   {low: 250, high: 1200, log: true}    # N m/rad  torso stiffness, every state [1065]
  b_d1:   {low: 20, high: 150, log: true}      # N m s/rad torso damping [99.3]
  th_b:   {low: 76, high: 90}                  # deg  torso attraction [79.2]
  k_d2@1: {low: 400, high: 1200}               # N m/rad  stance hip stiffness [743]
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
    family: {episodes: 4, max_steps: 25, seed: 31, terrain: 'rough:sigma=0.01,corr=0.2', robot: human_scale, early_stop: true}
objectives:
  - minimize: saturated
constraints:
  target_speed: {value: 0.81, tol: 0.02}   # m/s: mean of |v - 0.81| over the scenarios (a fall counts as 0 m/s)
  survival_time: {min: 1.0}                # every scenario walks the whole 10 s
  cot: {max: 0.184}                        # no dearer than Table II (c_mt 0.184)
  fall_rate: {max: 0.021}                  # at most 2 falls in the 100 steps (early_stop cuts beyond)
