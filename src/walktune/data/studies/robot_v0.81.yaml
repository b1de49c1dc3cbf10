# A 0.81 m/s gait in `joints` for the human_scale robot profile
# (configs/robots/human_scale.yaml: peak torques hip 113, knee 113, ankle
# 180 N m with a torque-speed line, rotor inertia, joint friction, copper
# losses). The speed library's gains fall there from every start (they were
# tuned where the 0.81 m/s entry asks for 168 N m at the hip and 282 N m at
# the ankle; docs/robot.md). This study looks for the lowest positive
# mechanical cost of transport at 0.81 +- 0.02 m/s that walks 10 s from fig4
# and fig5 under the profile, no dearer than Table II (c_mt 0.184 at most),
# and does not fall in 3 episodes of 20 steps on rough ground (sigma 10 mm)
# from the walking start (the family scenario: the robustness measurement's
# own episodes, walktune.tuning.family; fall_rate, falls per step, is on the
# scale of the speed and cost violations, where steps_walked would outweigh
# them).
#
# Warm start: robot_v0.81_start.yaml (v0.81 re-tuned on flat ground under the
# profile, its provenance says how). The space holds the stiffness and damping
# of stance and swing and the attraction angles, so that the torques can drop
# below the profile's limits.
#
# Not in it, measured (docs/robustness.md, "A gait for the human_scale robot"):
# - fig6: the gains that walk from fig6 under the profile found in a search
#   (fig6 alone, then fig4-6) cost cot_positive 0.24-0.27;
# - stride_spread: these gaits' heels strike twice at each landing (a re-strike
#   about 15 ms after the first); when this study ran, stride_spread compared
#   successive heel strikes of a leg and so measured the bounce (2-5). It now
#   compares landings (walktune.sim.landings: 0.07 for this gait), but the
#   study's record is kept as it ran; the limit cycle is checked with
#   `walktune stability` (floquet_max 0.2546).
# (The family names its robot: too; a family that names none runs on the study's.)
#
# Run (it resumes where it stopped):
#   walktune tune studies/robot_v0.81.yaml --workers 2 --storage results/robot_v0.81.log
name: robot_v0.81
description: pycma CMA-ES under robot human_scale; min cot_positive at 0.81 +- 0.02 m/s, walking from fig4/5/6
base_gains: robot_v0.81_start.yaml      # relative to this file's folder
actuation: joints
robot: human_scale
seed: 81
n_trials: 1200
sampler: {name: pycma, sigma0: 0.15, popsize: 12}
space:                                         # start value in brackets
  k_d1:   {low: 250, high: 1200, log: true}    # N m/rad  torso stiffness, every state [600]
  b_d1:   {low: 20, high: 150, log: true}      # N m s/rad torso damping [46.6]
  th_b:   {low: 76, high: 90}                  # deg  torso attraction [82.9]
  k_d2@1: {low: 400, high: 1200}               # N m/rad  stance hip stiffness [907]
  b_d2@1: {low: 100, high: 600, log: true}     # N m s/rad stance hip damping [325]
  th_l@1: {low: 62, high: 80}                  # deg  stance thigh attraction [73.3]
  k_d2@2: {low: 15, high: 250, log: true}      # N m/rad  heel-off hip stiffness [35.9]
  th_l@2: {low: 98, high: 130}                 # deg  heel-off thigh attraction [108.5]
  k_d2@3: {low: 20, high: 250, log: true}      # N m/rad  swing hip stiffness [66.2]
  th_l@3: {low: 108, high: 136}                # deg  swing thigh attraction [122]
  k_d3@1: {low: 10, high: 90, log: true}       # N m/rad  stance knee stiffness [27.6]
  b_d3@3: {low: 0.3, high: 5, log: true}       # N m s/rad swing knee damping [1.21]
  k_d4@1: {low: 3, high: 60, log: true}        # N m/rad  stance ankle stiffness [9.0]
  b_d4@1: {low: 2, high: 30, log: true}        # N m s/rad stance ankle damping [6.9]
  k_d4@2: {low: 3, high: 60, log: true}        # N m/rad  heel-off ankle stiffness [14.0]
  th_a@1: {low: -10, high: 10}                # deg  stance ankle attraction [0]
  th_a@2: {low: -15, high: 15}                # deg  heel-off ankle attraction (push-off) [0]
  th_a@3: {low: 5, high: 35}                   # deg  swing ankle attraction [25]
scenarios:
  - {initial: fig4, duration: 10}
  - {initial: fig5, duration: 10}
  - initial: fig4
    duration: 10
    family: {episodes: 3, max_steps: 20, seed: 0, terrain: 'rough:sigma=0.01,corr=0.2', robot: human_scale}
objectives:
  - minimize: cot
constraints:
  target_speed: {value: 0.81, tol: 0.02}   # m/s: mean of |v - 0.81| over the scenarios (a fall counts as 0 m/s)
  survival_time: {min: 1.0}                # every scenario walks the whole 10 s
  cot: {max: 0.184}                        # no dearer than Table II (c_mt 0.184 in docs/robustness.md's target)
  fall_rate: {max: 0.0}                    # no fall in the rough-ground episodes (falls per attempted step)
