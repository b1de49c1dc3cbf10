# A third round of the 0.81 m/s gait for the human_scale robot profile
# (configs/robots/human_scale.yaml), warm-started from the packaged
# robot_v0.81 (trial 624 of studies/robot_v0.81.yaml). The second round
# (studies/robot_v0.81_robust.yaml) minimised fall_rate over 8 x 30 steps and
# found nothing better: a family of 240 steps cannot rank fall rates of
# ~0.01 per step. Here the gaits are ranked by a measure that needs no falls:
# the gait sensitivity norm `gsn` of the limit cycle on flat ground under the
# profile (fd Jacobian; the sum of the floor-step GSN, per m, and the push
# GSN, per N s: for robot_v0.81 3.38 + 0.0024, so the floor step's part
# dominates), on the first scenario (fig4).
#
# Constraints keep the gait: 0.81 +- 0.02 m/s, walking 10 s from fig4 and
# fig5, cot_positive at most 0.184 (Table II's c_mt), and a small screen on
# rough ground (3 episodes of 20 steps, sigma 10 mm, seed 23: draws neither
# earlier round nor the measurement's seed 7 used) with at most 2 falls
# (fall_rate <= 0.034 of the attempted steps; early_stop cuts a trial beyond).
# fig6 is not in it: robot_v0.81 falls from fig6 at 1.59 s, so every trial
# near the warm start would be infeasible. No torque-margin constraint: the
# studies' metrics hold no peak torque aggregate.
#
# sigma0 0.10 (the second round's 0.03 stayed next to the warm start).
#
# Result (258 trials, 1885 s + 913 s at load 5-10; docs/robustness.md, "A third round"): ten feasible,
# gsn 2.90-3.43. On unseen draws (12 x 300 steps, sigma 10 mm, seeds 7, 9, 13) trial 13 (gsn 3.157,
# studies/robot_v0.81_gsn_trial13.yaml) falls half as often as robot_v0.81 (4.8e-3 against 1.0e-2 per
# step, MFPT 207 against 97), but the three lowest-gsn trials (#239, #254, #236: 2.90-2.96) fall two to
# four times as often (MFPT 31-59 on seed 7): the GSN does not rank falls. Trial 13 gives up push margin
# and basin; nothing packaged.
#
# Run (it resumes where it stopped):
#   walktune tune studies/robot_v0.81_gsn.yaml --workers 2 --storage results/robot_v0.81_gsn.log
name: robot_v0.81_gsn
description: pycma CMA-ES under robot human_scale from robot_v0.81; min gsn at 0.81 +- 0.02 m/s, cot <= 0.184
base_gains: robot_v0.81
actuation: joints
robot: human_scale
seed: 83
n_trials: 400
sampler: {name: pycma, sigma0: 0.10, popsize: 12}
space:                                         # start value (robot_v0.81) in brackets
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
    family: {episodes: 3, max_steps: 20, seed: 23, terrain: 'rough:sigma=0.01,corr=0.2', robot: human_scale, early_stop: true}
objectives:
  - minimize: gsn
constraints:
  target_speed: {value: 0.81, tol: 0.02}   # m/s: mean of |v - 0.81| over the scenarios (a fall counts as 0 m/s)
  survival_time: {min: 1.0}                # every scenario walks the whole 10 s
  cot: {max: 0.184}                        # no dearer than Table II (c_mt 0.184)
  fall_rate: {max: 0.034}                  # at most 2 falls in the 60 steps (early_stop cuts beyond)
