# A fourth round of the 0.81 m/s gait for the human_scale robot profile
# (configs/robots/human_scale.yaml), warm-started from the packaged
# robot_v0.81 (trial 624 of studies/robot_v0.81.yaml), with the start the
# earlier rounds left out: fig6 (the biped on one foot at rest), from which
# robot_v0.81 falls backwards at 1.59 s. The issue asks every robust library
# entry to walk from fig4, fig5 and fig6 under the profile and to recover
# from the paper's six pushes; this study asks whether a gait of this
# controller near robot_v0.81 does, and at what cost.
#
# Scenarios: fig4, fig5 and fig6 unpushed, and the three pushes robot_v0.81
# does not recover (+200 N for 0.2 s at 4 s from fig4; +-200 N at 5.8 s from
# fig6, where it falls before the push), each 10 s. Constraints: 0.81 +-
# 0.02 m/s and every scenario walked to its end; no cost bound, so that the
# objective (the mean cot_positive over the scenarios, pushed ones included)
# says what a gait that walks from all three starts costs against Table II's
# 0.184. No rough-ground family: a trial stays a few seconds; the MFPT of a
# candidate is measured afterwards on unseen draws (docs/robustness.md).
#
# Result (1228 trials in 2402 s, one worker; docs/robustness.md, "Where the profile's limits stop a robot
# gait"): no feasible trial. 642 trials walked from fig6, 457 from fig4, fig5 and fig6 (0.24-0.848 m/s, none
# inside 0.81 +- 0.02 from every start; #43 at 0.845-0.848 m/s, cot_positive 0.187-0.204), 116 through all
# six scenarios (at most 0.742 m/s; #601, the least infeasible, 0.68-0.69 m/s, cot 0.20). On rough ground
# (12 x 300 steps, sigma 10 mm, seed 7) #43 has an MFPT of 27.7 and #601 of 7.1 steps (robot_v0.81 115):
# nothing packaged.
#
# Run (it resumes where it stopped; one worker, niced, 40 min):
#   nice -n 5 walktune tune studies/robot_v0.81_fig6.yaml --workers 1 --storage results/robot_v0.81_fig6.log --timeout 2400
name: robot_v0.81_fig6
description: pycma CMA-ES under robot human_scale from robot_v0.81; min cot at 0.81 +- 0.02 m/s walking from fig4/5/6 and three pushes
base_gains: robot_v0.81
actuation: joints
robot: human_scale
seed: 86
n_trials: 2000
sampler: {name: pycma, sigma0: 0.15, popsize: 12}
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
  - {initial: fig6, duration: 10}
  - {initial: fig4, duration: 10, pushes: [{at: 4.0, duration: 0.2, force: 200}]}
  - {initial: fig6, duration: 10, pushes: [{at: 5.8, duration: 0.2, force: 200}]}
  - {initial: fig6, duration: 10, pushes: [{at: 5.8, duration: 0.2, force: -200}]}
objectives:
  - minimize: cot
constraints:
  target_speed: {value: 0.81, tol: 0.02}   # m/s: mean of |v - 0.81| over the scenarios (a fall counts as 0 m/s)
  survival_time: {min: 1.0}                # every scenario walks the whole 10 s
