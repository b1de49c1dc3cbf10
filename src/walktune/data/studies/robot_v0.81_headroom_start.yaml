# A candidate 0.81 m/s gait for the human_scale robot profile, not packaged: trial 13 of
# studies/robot_v0.81_gsn.yaml (min gsn, 158 trials), written by `walktune export robot_v0.81_gsn --storage
# results/robot_v0.81_gsn.log --trial 13` (`--gains docs/robustness/robot_v0.81_gsn_trial13.yaml`).
# Measured under --robot human_scale (walktune simulate ... --initial figN --json, 10 s): fig4 walking 0.814 m/s,
# cot_positive 0.1775, cot_total 0.357; fig5 walking 0.813 m/s, cot_positive 0.1744, cot_total 0.350; fig6 falls at
# 1.61 s. Peak |u| hip 113.0 (its limit, 4-6 % of the walk), knee 83.8, ankle 140.7 N m.
# MFPT on rough ground, sigma 10 mm (walktune robustness --gains THIS --robot human_scale --terrain
# rough:sigma=0.01,corr=0.2 --episodes 12 --max-steps 300 --workers 1): seed 7: 1926 steps, 9 falls, MFPT 215
# (95 % lower bound 123.4); seed 9: 1982 steps, 10 falls, MFPT 199.2 (lower bound 117.6); robot_v0.81 on the
# same draws: 1140 steps, 10 falls, MFPT 115 (68) and 848 steps, 11 falls, MFPT 78.1 (47.4); seed 13: 1863 steps,
# 9 falls, MFPT 208 (119.4) against robot_v0.81's 1080 steps, 11 falls, MFPT 99.2 (60.1). sigma 5 / 20 mm
# (6 x 150, seed 7): 900 steps, no fall (lower bound 301) / 158 steps, 6 falls, MFPT 27.3 (14.1).
# Stability (walktune stability --gains THIS --robot human_scale): floquet_max 0.238, GSN floor step 3.153 per m,
# push 0.0041 per N s; push margins +197 / -244 N; basin 6 of 12 (r 0.05). Pushes (+-200 N, 0.2 s): 2/6
# recovered (backward from fig4 and fig5). Why it is not packaged: docs/robustness.md, "A third round".
# walktune gain set, laid out like Tables II/III of Braun & Goldfarb (2009):
# k_d* in N m/rad, b_d* in N m s/rad, angles (th_b, th_l, th_a) in degrees from the +x axis.
name: robot_v0.81_gsn-trial13
description: trial 13 of the walktune study robot_v0.81_gsn
th_b: 79.19562445004054
states:
  1: {k_d1: 1024.5190070611345, k_d2: 744.8480629030678, k_d3: 55.41743939320866, k_d4: 42.470100808547365,
    b_d1: 77.96200845422295, b_d2: 126.5722164554918, b_d3: 5, b_d4: 14.79231753677016, th_l: 79.2535156135607,
    th_a: -11.71376380204456}
  2: {k_d1: 1024.5190070611345, k_d2: 58.277190187463184, k_d3: 30, k_d4: 22.617088385387895, b_d1: 77.96200845422295,
    b_d2: 1, b_d3: 5, b_d4: 12.931365158703244, th_l: 112.56927765688002, th_a: -10.606539790205675}
  3: {k_d1: 1024.5190070611345, k_d2: 73.35803157515812, k_d3: 0, k_d4: 5, b_d1: 77.96200845422295, b_d2: 1,
    b_d3: 0.25692599913399994, b_d4: 1, th_l: 121.40374202177661, th_a: 26.62325056572673}
  4: {k_d1: 1024.5190070611345, k_d2: 0, k_d3: 30, k_d4: 5, b_d1: 77.96200845422295, b_d2: 0, b_d3: 5,
    b_d4: 1, th_l: null, th_a: 0}
provenance:
  study: robot_v0.81_gsn
  storage: results/robot_v0.81_gsn.log
  trial: 13
  values: [3.1568984825290936]
  objectives:
  - {minimize: gsn}
  feasible: true
  constraints: {target_speed: -0.016307733732628525, survival_time.min: 0.0, cot.max: -0.007567116763493392,
    fall_rate.max: -0.013591836734693882}
  scores: {survived: 1.0, survival_time: 1.0, cot: 0.1764328832365066, speed: 0.8136922662673715, speed_error: 0.0036922662673714766,
    stride_spread: 0.023487218675785047, double_support: 0.2221991626543065, gsn: 3.1568984825290936,
    fall_rate: 0.02040816326530612, steps_walked: 16.0}
  params: {k_d1: 1024.5190070611345, b_d1: 77.96200845422295, th_b: 79.19562445004054, k_d2@1: 744.8480629030678,
    b_d2@1: 126.5722164554918, th_l@1: 79.2535156135607, k_d2@2: 58.277190187463184, th_l@2: 112.56927765688002,
    k_d2@3: 73.35803157515812, th_l@3: 121.40374202177661, k_d3@1: 55.41743939320866, b_d3@3: 0.25692599913399994,
    k_d4@1: 42.470100808547365, b_d4@1: 14.79231753677016, k_d4@2: 22.617088385387895, th_a@1: -11.71376380204456,
    th_a@2: -10.606539790205675, th_a@3: 26.62325056572673}
  seed: 83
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
    family: {episodes: 3, max_steps: 20, seed: 23, terrain: 'rough:sigma=0.01,corr=0.2', robot: human_scale,
      early_stop: true}
  base_gains: /work/wt/robustgait/src/walktune/data/gains/speeds_robot/v0.81.yaml
  study_file: studies/robot_v0.81_gsn.yaml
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
    sampling: {rate: null, delay: 0.0, min_force: 10.0, min_force_rate: null, contact_trigger: null}
    sensors: {encoder_resolution: 0.0, angle_noise: 0.0, rate_noise: 0.0, imu_angle_noise: 0.0, imu_rate_noise: 0.0,
      contact_gap: 0.001, knee_gap: 0.0, release_rate: 0.01, release_accel: null}
    friction_mu: null
