"""The robot profile's YAML schema as data: every field's unit, bounds and default.

A profile file (configs/robots/NAME.yaml)::

    name: human_scale
    description: ...
    actuators:                 # per joint, both legs alike; all three required
      hip:   {peak_torque: 113, no_load_speed: 10, rotor_inertia: 0.08,
              viscous: 0.5, coulomb: 1.0,
              motor: {torque_constant: 0.07, resistance: 0.3, gear_ratio: 80}}
      knee:  {...}
      ankle: {...}
    sampling: {rate: null, delay: 0, min_force: 10,   # Hz (null: continuous), s, N
               min_force_rate: null,              # N/s (null: min_force at every rate)
               contact_trigger: null}             # s (null: no triggered sample)
    sensors:  {encoder_resolution: 0, angle_noise: 0, rate_noise: 0,
               imu_angle_noise: 0, imu_rate_noise: 0,   # rad, rad/s
               contact_gap: 0.001, knee_gap: 0,         # m, rad
               release_rate: 0.01,                     # m/s
               release_accel: null}                    # m/s^2 (null: release_rate at every rate)
    friction_mu: null                      # ground friction, null: no slip

Each row of a table below is (key, unit, lower bound, lower bound strict,
upper bound, default, null allowed, meaning): the reader
(`walktune.robot.profile`) checks every value against it and names the
file, the field and the value in a one-line error. A null where allowed
means "none" (an unlimited torque, no torque-speed limit, continuous
sampling, infinite ground friction).
"""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["ACTUATOR", "JOINTS", "MAX_DELAY_S", "MOTOR", "SAMPLING", "SENSORS", "TOP", "Spec"]

#: the actuated joints of a leg (both legs alike), in the order of u of eq. (15) per leg
JOINTS = ("hip", "knee", "ankle")

#: s: the longest sensing delay a profile may carry ("a delay longer than a
#: step" is refused): a walking step of the
#: paper's gaits lasts 0.5-1 s (step_period of the library's entries); a
#: delay longer than half of the shortest leaves the controller blind for a step
MAX_DELAY_S = 0.25


@dataclass(frozen=True)
class Spec:
    """One field: key; unit; lo (lower bound) with lo_strict (value must be
    > lo rather than >= lo); hi (upper bound or None); default (None: null);
    nullable: null allowed (meaning "none"); doc."""

    key: str
    unit: str
    lo: float
    lo_strict: bool
    hi: float | None
    default: float | None
    nullable: bool
    doc: str


#: per-joint actuator fields (N m, rad/s, kg m^2, N m s/rad, N m)
ACTUATOR = (
    Spec("peak_torque", "N m", 0.0, True, None, None, True, "largest |u| of the joint; null: unlimited"),
    Spec("no_load_speed", "rad/s", 0.0, True, None, None, True,
         "joint speed at which the motoring torque limit falls linearly to 0; null: no torque-speed limit"),
    Spec("rotor_inertia", "kg m^2", 0.0, False, None, 0.0, False,
         "rotor inertia reflected at the joint (I_rotor G^2), added to M as I_r d^T d"),
    Spec("viscous", "N m s/rad", 0.0, False, None, 0.0, False, "viscous joint friction: -viscous * omega"),
    Spec("coulomb", "N m", 0.0, False, None, 0.0, False, "Coulomb joint friction: -coulomb * sign(omega)"),
)

#: the motor model of a joint (copper losses R i^2, i = u / (k_t G))
MOTOR = (
    Spec("torque_constant", "N m/A", 0.0, True, None, None, False, "motor torque constant k_t"),
    Spec("resistance", "ohm", 0.0, False, None, None, False, "winding resistance R (terminal, phase to phase)"),
    Spec("gear_ratio", "1", 0.0, True, None, None, False, "gear ratio G (motor turns per joint turn)"),
)

#: the controller's sampling
SAMPLING = (
    Spec("rate", "Hz", 0.0, True, None, None, True, "controller rate with a zero-order hold; null: continuous"),
    Spec("delay", "s", 0.0, False, MAX_DELAY_S, 0.0, False, "sensing delay"),
    Spec("min_force", "N", 0.0, False, 1000.0, 10.0, False,
         "the least normal force eq. (13)'s QP asks of a sensed foot point (a point held at zero force lifts "
         "off or strikes again at the first drift of the held torques)"),
    Spec("min_force_rate", "N/s", 0.0, False, 1e7, None, True,
         "the least force as a drift over one held period: the QP asks min_force_rate / rate where that is "
         "less than min_force (so it vanishes as the rate rises); null: min_force at every rate"),
    Spec("contact_trigger", "s", 0.0, False, MAX_DELAY_S, None, True,
         "a contact event (a switch latching an arrival, or the plant's held set changing) triggers an extra "
         "controller sample this long after it, besides the periodic ones (a foot-contact interrupt); null: none"),
)

#: the sensors (standard deviations of Gaussian noise; a resolution is a quantisation step)
SENSORS = (
    Spec("encoder_resolution", "rad", 0.0, False, 0.1, 0.0, False, "joint encoder quantisation step; 0: exact"),
    Spec("angle_noise", "rad", 0.0, False, 0.5, 0.0, False, "joint angle noise (standard deviation)"),
    Spec("rate_noise", "rad/s", 0.0, False, 10.0, 0.0, False, "joint rate noise (standard deviation)"),
    Spec("imu_angle_noise", "rad", 0.0, False, 0.5, 0.0, False, "IMU torso angle noise (standard deviation)"),
    Spec("imu_rate_noise", "rad/s", 0.0, False, 10.0, 0.0, False, "IMU torso rate noise (standard deviation)"),
    Spec("contact_gap", "m", 0.0, False, 0.05, 0.001, False,
         "a foot point's contact switch is on while it is held, or (once on) while it stays within this of "
         "the ground"),
    Spec("knee_gap", "rad", 0.0, False, 0.2, 0.0, False,
         "a knee reads at its stop while it is held, or (once on) while it stays within this of it"),
    Spec("release_rate", "m/s", 0.0, False, 10.0, 0.01, False,
         "a switch kept on within its gap reads off once its point leaves faster than this (rad/s at a knee; "
         "0: as soon as it leaves)"),
    Spec("release_accel", "m/s^2", 0.0, False, 1e6, None, True,
         "the release rate as a drift over one held period: a switch reads off once its point leaves faster "
         "than release_accel / rate where that is less than release_rate (rad/s^2 at a knee); null: "
         "release_rate at every rate"),
)

#: top-level numbers
TOP = (
    Spec("friction_mu", "1", 0.0, True, None, None, True, "ground friction coefficient; null: infinite (no slip)"),
)
