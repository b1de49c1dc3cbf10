# walktune robot profile: electric actuators sized for this 75 kg, 1.8 m biped (Table I).
#
# Peak torques: human joint moments in level walking at natural cadence
# (Winter, "Biomechanics and Motor Control of Human Movement", 2nd ed. 1990,
# and "The Biomechanics and Motor Control of Human Gait", 1987, the source of
# Table I's segment data): hip near 1.0 N m/kg, knee near 0.8-1.0 N m/kg,
# ankle plantarflexion near 1.6 N m/kg. For M = 75 kg that is 75, 75 and
# 120 N m; with a stated margin of 1.5x for faster gaits and disturbances:
# hip 113, knee 113, ankle 180 N m. (A humanoid of similar size, Mithra:
# 75 kg, 1.75 m, Semasinghe, Taylor & Rezazadeh, Robotics 14(3):28, 2025,
# was designed to these human figures.)
# No-load speeds: human peak joint rates in walking are near 4 rad/s (hip),
# 7-8 rad/s (knee, swing) and 5 rad/s (ankle, push-off) (Winter 1987);
# the no-load speeds below are 2.5x, 2x and 2.4x those, so that the peak
# torque is available up to a typical walking rate and falls linearly to 0
# at the no-load speed (a DC motor's line; the convention is in
# walktune.robot.actuation).
# Motors: an assumed, representative class of geared brushless motor (not
# one datasheet): k_t = 0.07 N m/A, R = 0.3 ohm (phase to phase), G = 80
# (hip, knee) and 100 (ankle); peak currents 20 A (hip, knee) and 26 A
# (ankle); rotor inertia 1.2e-5 kg m^2 reflected as I G^2 (0.077 and
# 0.12 kg m^2); joint friction of a harmonic drive of this size: viscous
# 0.5 N m s/rad, Coulomb 1 N m (assumed, about 1 % of the peak torque).
# Left at the paper's value: the sampling (continuous, no delay: the sampled
# controller does not walk the library's gaits, docs/robot.md), the sensors (exact) and the ground
# (no slip, friction_mu null).
name: human_scale
description: electric actuators sized from human joint moments (Winter 1990) with a 1.5x margin, geared motors
actuators:
  hip:
    peak_torque: 113           # N m: 1.0 N m/kg x 75 kg x 1.5 (Winter 1990)
    no_load_speed: 10          # rad/s: 2.5x the hip's 4 rad/s in walking (Winter 1987)
    rotor_inertia: 0.077       # kg m^2: 1.2e-5 kg m^2 x 80^2 (assumed motor class)
    viscous: 0.5               # N m s/rad (assumed)
    coulomb: 1.0               # N m (assumed)
    motor: {torque_constant: 0.07, resistance: 0.3, gear_ratio: 80}   # N m/A, ohm, 1 (assumed)
  knee:
    peak_torque: 113           # N m: 1.0 N m/kg x 75 kg x 1.5 (Winter 1990)
    no_load_speed: 15          # rad/s: 2x the knee's 7-8 rad/s in swing (Winter 1987)
    rotor_inertia: 0.077       # kg m^2: 1.2e-5 kg m^2 x 80^2
    viscous: 0.5               # N m s/rad
    coulomb: 1.0               # N m
    motor: {torque_constant: 0.07, resistance: 0.3, gear_ratio: 80}   # N m/A, ohm, 1
  ankle:
    peak_torque: 180           # N m: 1.6 N m/kg x 75 kg x 1.5 (Winter 1990)
    no_load_speed: 12          # rad/s: 2.4x the ankle's 5 rad/s at push-off (Winter 1987)
    rotor_inertia: 0.12        # kg m^2: 1.2e-5 kg m^2 x 100^2
    viscous: 0.5               # N m s/rad
    coulomb: 1.0               # N m
    motor: {torque_constant: 0.07, resistance: 0.3, gear_ratio: 100}  # N m/A, ohm, 1
sampling:
  rate: null                   # Hz; the paper's (continuous): see docs/robot.md for the sampled one
  delay: 0                     # s; the paper's
  min_force: 10                # N: the least normal force the sampled controller asks of a sensed foot point (sampled only)
  min_force_rate: null         # N/s: ... or this over the rate where less (null: min_force at every rate; sampled only)
  contact_trigger: null        # s: a contact event triggers a controller sample this long after it (null: none; sampled only)
sensors:                       # the paper's: exact
  encoder_resolution: 0        # rad
  angle_noise: 0               # rad
  rate_noise: 0                # rad/s
  imu_angle_noise: 0           # rad
  imu_rate_noise: 0            # rad/s
  contact_gap: 0.001           # m: a foot switch, once on, stays on within 1 mm of the ground (sampled only)
  knee_gap: 0                  # rad: a knee reads at its stop only while held (sampled only)
  release_rate: 0.01           # m/s: ... unless its point leaves faster than 1 cm/s (sampled only)
  release_accel: null          # m/s^2: ... or than this over the rate where less (null: release_rate at every rate; sampled only)
friction_mu: null              # the paper's ground: no slip
