"""The sampled controller's state for the compiled driver (`walktune/codegen/driver.c`, WT_HELD).

A robot profile with a finite controller rate, a sensing delay or noisy
sensors runs the 'held' plant variant: the torques u_hold of p drive the
joints (a zero-order hold), and the driver's own loop (wt_drive_sampled_held,
not a Python loop per sample) senses the state at each sample instant
t_k = k T (encoders quantised, angle, rate and IMU noise from a seeded
splitmix64, the contact switches), computes u of eq. (15) there and applies
it at t_k + delay; a contact event may trigger an extra sample
(`Sampling.contact_trigger`), and the QP's least force and the switches'
release rate may scale with the period (`Sampling.least_force`,
`Sensors.release_at`). `samp_vector` builds the state vector `samp` the driver
keeps between its calls (laid out as the C enum S_*, `SAMP` here).
"""
from __future__ import annotations

import math

import numpy as np

from walktune.plant.layout import AUX, GUARDS, P
from walktune.robot.profile import RobotProfile
from walktune.robot.sampling import MAX_PIPELINE, sampling_problem

__all__ = ["FIFO_W", "HOLD_TOLERANCE", "MAX_PIPELINE", "SAMP", "TRIGGER_ROOM", "samp_vector", "sampling_problem"]

#: the scalars of samp, in driver_sampled.c's enum S_* order, then the FIFO
SAMP = ("period", "delay", "k", "started", "head", "count", "cap", "rng", "encoder_resolution", "angle_noise",
        "rate_noise", "imu_angle_noise", "imu_rate_noise", "u_hold", "act", "np", "sensed", "gap", "contact_gap",
        "knee_gap", "naux", "ng", "latch", "min_force", "release_rate", "trigger", "t_trig", "last_act", "trig_room",
        "hold_tol")
#: doubles per FIFO entry: the time the torques arrive (s) and the six torques (N m)
FIFO_W = 7
#: FIFO entries for triggered samples beyond the periodic samples' count (with a delay)
TRIGGER_ROOM = 64
#: the held flow's tolerances (its Bogacki-Shampine steps between the samples, driver_hold.c) are the
#: rollout's (`SimOptions` rtol, atol, atol_rate, wtol) times this
HOLD_TOLERANCE = 1.0


def samp_vector(robot: RobotProfile, seed: int) -> np.ndarray:
    """The driver's samp (SAMP, then the FIFO) for a profile's sampling and sensors and a seed (>= 0).
    A continuous controller (rate inf) with noisy sensors samples at 1 MHz."""
    rate = robot.sampling.rate if math.isfinite(robot.sampling.rate) else 1e6
    delay = robot.sampling.delay
    periodic = int(delay * rate) + 3  # the periodic samples in flight, at most
    # triggered samples (a contact event's, `RobotProfile.sampling.contact_trigger`) get room of their own:
    # as many as the periodic ones and TRIGGER_ROOM more (a triggered sample finding it full is dropped)
    triggered = periodic + TRIGGER_ROOM if math.isfinite(robot.sampling.contact_trigger) and delay > 0 else 0
    cap = periodic + triggered
    samp = np.zeros(len(SAMP) + FIFO_W * cap)
    s = robot.sensors
    values = {"period": 1.0 / rate, "delay": delay, "k": 0.0, "started": 0.0, "head": 0.0, "count": 0.0,
              "cap": float(cap), "encoder_resolution": s.encoder_resolution, "angle_noise": s.angle_noise,
              "rate_noise": s.rate_noise, "imu_angle_noise": s.imu_angle_noise, "imu_rate_noise": s.imu_rate_noise,
              "u_hold": float(P.slice("u_hold").start), "act": float(P.slice("act").start), "np": float(P.size),
              "gap": float(AUX.slice("gap").start), "contact_gap": s.contact_gap, "knee_gap": s.knee_gap,
              "min_force": robot.sampling.least_force(rate), "release_rate": s.release_at(rate),
              "trigger": robot.sampling.contact_trigger if math.isfinite(robot.sampling.contact_trigger) else -1.0,
              "t_trig": -1.0, "last_act": -1.0, "trig_room": float(triggered), "hold_tol": HOLD_TOLERANCE,
              "naux": float(AUX.size), "ng": float(GUARDS.size)}
    for name, value in values.items():
        samp[SAMP.index(name)] = value
    samp[SAMP.index("rng"):SAMP.index("rng") + 1].view(np.uint64)[0] = np.uint64(seed)
    return samp
