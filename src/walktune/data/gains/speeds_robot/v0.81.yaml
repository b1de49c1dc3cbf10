# walktune gait for the human_scale robot profile: 0.81 m/s in `joints` (`--gains robot_v0.81`).
# Trial 624 of studies/robot_v0.81.yaml (CMA-ES, 733 trials), exported with `walktune export robot_v0.81
# --storage results/robot_v0.81b.log --trial 624 --check` (the trial's scores reproduced exactly).
# Measured under --robot human_scale (walktune simulate --gains robot_v0.81 --robot human_scale --initial figN
# --json, 10 s): fig4 walking 0.792 m/s, cot_positive 0.1849, cot_total 0.3748; fig5 walking 0.793 m/s,
# cot_positive 0.1778, cot_total 0.3682 (the study's mean cot 0.1825 <= 0.184); fig6 falls at 1.59 s.
# Peak |u| hip 113.0 (its limit, 7-9 % of the walk), knee 83.7, ankle 141.9 N m.
# Pushes (walktune push ... --robot human_scale --both-directions, +-200 N, 0.2 s): 3/6 recovered (fig5 at
# 5.1 s both ways, fig4 at 4 s backward; +200 N from fig4 falls at 7.12 s; from fig6 it falls before the push).
# MFPT on rough ground, sigma 10 mm (walktune robustness --gains robot_v0.81 --robot human_scale --terrain
# rough:sigma=0.01,corr=0.2 --workers 2): 4 x 250, seed 1: 243 steps, 4 falls, MFPT 61.8 (95 % lower bound
# 27.3); 12 x 300, seed 3: 1008 steps, 12 falls, MFPT 85 (lower bound 52.7). Far below the 1e4 target.
# sigma 5 / 10 / 20 mm (6 x 150, seed 2): MFPT 416 / 240 / 11.7 steps (lower bounds 133 / 93 / 6.2).
# floquet_max: not measured (walktune stability finds no fixed point: each landing strikes the heel twice,
# 15 ms apart, and the analysis takes that as the stride time). Details: docs/robustness.md.
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: robot_v0.81-trial624
description: trial 624 of the walktune study robot_v0.81
th_b: 79.1662295958463
states:
  1: {k_d1: 1064.7768950780592, k_d2: 742.8442881797921, k_d3: 61.443092098394075, k_d4: 52.37151120009251,
    b_d1: 99.30480667378097, b_d2: 152.4062804897586, b_d3: 5, b_d4: 14.215193379099277, th_l: 78.3899334005657,
    th_a: -9.80748221898768}
  2: {k_d1: 1064.7768950780592, k_d2: 45.942832719635774, k_d3: 30, k_d4: 16.606753902797713, b_d1: 99.30480667378097,
    b_d2: 1, b_d3: 5, b_d4: 12.931365158703244, th_l: 115.16024353721734, th_a: -7.787372416140429}
  3: {k_d1: 1064.7768950780592, k_d2: 77.0461800692366, k_d3: 0, k_d4: 5, b_d1: 99.30480667378097, b_d2: 1,
    b_d3: 0.3010432406987057, b_d4: 1, th_l: 120.35991726589529, th_a: 25.098501730863198}
  4: {k_d1: 1064.7768950780592, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 99.30480667378097, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: robot_v0.81
  storage: results/robot_v0.81b.log
  trial: 624
  values: [0.18251032777902262]
  objectives:
  - {minimize: cot}
  feasible: true
  constraints: {target_speed: -0.0023256074341087944, survival_time.min: 0.0, cot.max: -0.0014896722209773727,
    fall_rate.max: 0.0}
  scores: {survived: 1.0, survival_time: 1.0, cot: 0.18251032777902262, speed: 0.7923256074341088, speed_error: 0.017674392565891206,
    stride_spread: 4.20176789547082, double_support: 0.24543302473244025, fall_rate: 0.0, steps_walked: 20.0}
  params: {k_d1: 1064.7768950780592, b_d1: 99.30480667378097, th_b: 79.1662295958463, k_d2@1: 742.8442881797921,
    b_d2@1: 152.4062804897586, th_l@1: 78.3899334005657, k_d2@2: 45.942832719635774, th_l@2: 115.16024353721734,
    k_d2@3: 77.0461800692366, th_l@3: 120.35991726589529, k_d3@1: 61.443092098394075, b_d3@3: 0.3010432406987057,
    k_d4@1: 52.37151120009251, b_d4@1: 14.215193379099277, k_d4@2: 16.606753902797713, th_a@1: -9.80748221898768,
    th_a@2: -7.787372416140429, th_a@3: 25.098501730863198}
  seed: 81
  sampler: pycma
  actuation: joints
  target_speed: 0.81
  scenarios:
  - {name: fig4, initial: fig4, duration: 10.0, robot: human_scale}
  - {name: fig5, initial: fig5, duration: 10.0, robot: human_scale}
  - name: fig4/family3x20
    initial: fig4
    duration: 10.0
    robot: human_scale
    family: {episodes: 3, max_steps: 20, seed: 0, terrain: 'rough:sigma=0.01,corr=0.2', robot: human_scale}
  base_gains: studies/robot_v0.81_start.yaml
  study_file: studies/robot_v0.81.yaml
  walktune_version: 0.1.0
  robot:
    name: human_scale
    description: electric actuators sized from human joint moments (Winter 1990) with a 1.5x margin, geared
      motors
    actuators:
      hip:
        peak_torque: 113.0
        no_load_speed: 10.0
        rotor_inertia: 0.077
        viscous: 0.5
        coulomb: 1.0
        motor: {torque_constant: 0.07, resistance: 0.3, gear_ratio: 80.0}
      knee:
        peak_torque: 113.0
        no_load_speed: 15.0
        rotor_inertia: 0.077
        viscous: 0.5
        coulomb: 1.0
        motor: {torque_constant: 0.07, resistance: 0.3, gear_ratio: 80.0}
      ankle:
        peak_torque: 180.0
        no_load_speed: 12.0
        rotor_inertia: 0.12
        viscous: 0.5
        coulomb: 1.0
        motor: {torque_constant: 0.07, resistance: 0.3, gear_ratio: 100.0}
    sampling: {rate: null, delay: 0.0, min_force: 10.0}
    sensors: {encoder_resolution: 0.0, angle_noise: 0.0, rate_noise: 0.0, imu_angle_noise: 0.0, imu_rate_noise: 0.0,
      contact_gap: 0.001, knee_gap: 0.0, release_rate: 0.01}
    friction_mu: null
