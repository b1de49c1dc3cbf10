# walktune robot profile: the paper's world (Braun & Goldfarb 2009).
# No torque limits, no rotor inertia, no joint friction, no motor losses;
# the controller acts continuously on the exact state, without delay; the
# ground holds a foot without slip. Every kernel output is today's.
name: paper
description: the paper's world - unlimited torques, a continuous controller on the exact state
actuators:                     # per joint, both legs alike
  hip:   {peak_torque: null, no_load_speed: null, rotor_inertia: 0, viscous: 0, coulomb: 0, motor: null}
  knee:  {peak_torque: null, no_load_speed: null, rotor_inertia: 0, viscous: 0, coulomb: 0, motor: null}
  ankle: {peak_torque: null, no_load_speed: null, rotor_inertia: 0, viscous: 0, coulomb: 0, motor: null}
sampling:
  rate: null                   # Hz; null: continuous
  delay: 0                     # s
  min_force: 10                # N: the least normal force the sampled controller asks of a sensed foot point (sampled only)
  min_force_rate: null         # N/s: ... or this over the rate where less (null: min_force at every rate; sampled only)
  contact_trigger: null        # s: a contact event triggers a controller sample this long after it (null: none; sampled only)
sensors:
  encoder_resolution: 0        # rad
  angle_noise: 0               # rad
  rate_noise: 0                # rad/s
  imu_angle_noise: 0           # rad
  imu_rate_noise: 0            # rad/s
  contact_gap: 0.001           # m: a foot switch, once on, stays on within 1 mm of the ground (sampled only)
  knee_gap: 0                  # rad: a knee reads at its stop only while held (sampled only)
  release_rate: 0.01           # m/s: ... unless its point leaves faster than 1 cm/s (sampled only)
  release_accel: null          # m/s^2: ... or than this over the rate where less (null: release_rate at every rate; sampled only)
friction_mu: null              # ground friction coefficient; null: infinite (no slip)
