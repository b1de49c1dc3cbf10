"""The robot profile: the actuators, the controller's sampling and the sensors a gait is judged with.

`load_robot(name_or_path)` reads a packaged profile by name (``paper``,
``human_scale``: walktune/data/robots/NAME.yaml, mirrored in
configs/robots/) or a YAML file (`walktune.robot.schema` gives the fields,
their units, bounds and defaults). Every problem is one ConfigError line
naming the file, the field and the value ("did you mean" for a misspelt
key).

`paper` is the paper's world: no torque limits, no rotor inertia or joint
friction, no motor losses, a continuous controller on the exact state
(`RobotProfile.is_paper`); it leaves every kernel output unchanged.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from walktune.config import Fields, data_file, did_you_mean, load_yaml, show_value
from walktune.errors import ConfigError
from walktune.robot.sampling import sampled_world_problem, sampling_problem
from walktune.robot.schema import ACTUATOR, JOINTS, MOTOR, SAMPLING, SENSORS, TOP, Spec

__all__ = ["INF", "Actuator", "Actuators", "Motor", "RobotProfile", "Sampling", "Sensors", "load_robot",
           "packaged_robot_names", "robot_from_dict", "robot_path"]

INF = math.inf
_TOP_KEYS = ("name", "description", "actuators", "sampling", "sensors", "friction_mu")


@dataclass(frozen=True)
class Motor:
    """A joint's motor model. torque_constant: k_t, N m/A; resistance: R,
    ohm; gear_ratio: G, 1. The motor current is i = u / (k_t G) (u the joint
    torque, N m) and the copper loss R i^2 = copper * u^2 (W)."""

    torque_constant: float
    resistance: float
    gear_ratio: float

    @property
    def copper(self) -> float:
        """R / (k_t G)^2: copper loss per squared joint torque, W/(N m)^2."""
        return self.resistance / (self.torque_constant * self.gear_ratio) ** 2


@dataclass(frozen=True)
class Actuator:
    """One joint's actuator (both legs alike).

    peak_torque: N m, the largest |u| (INF: unlimited); no_load_speed: rad/s,
    the joint speed at which the motoring torque limit falls linearly to 0
    (INF: no torque-speed limit; the quadrant convention is in
    `walktune.robot.actuation`); rotor_inertia: kg m^2, reflected at the joint
    (I_rotor G^2); viscous: N m s/rad and coulomb: N m, the joint friction
    -viscous omega - coulomb sign(omega); motor: the motor model (None: no
    copper losses).
    """

    peak_torque: float = INF
    no_load_speed: float = INF
    rotor_inertia: float = 0.0
    viscous: float = 0.0
    coulomb: float = 0.0
    motor: Motor | None = None

    @property
    def copper(self) -> float:
        """W/(N m)^2: the motor's copper loss per squared joint torque (0 without a motor)."""
        return 0.0 if self.motor is None else self.motor.copper


@dataclass(frozen=True)
class Actuators:
    """The actuators of the hip, knee and ankle (`Actuator`), both legs alike."""

    hip: Actuator = field(default_factory=Actuator)
    knee: Actuator = field(default_factory=Actuator)
    ankle: Actuator = field(default_factory=Actuator)

    def per_joint(self) -> tuple[Actuator, ...]:
        """The six actuators in the order of u of eq. (15): right hip, knee, ankle, left hip, knee, ankle."""
        return (self.hip, self.knee, self.ankle) * 2


@dataclass(frozen=True)
class Sampling:
    """The controller's sampling. rate: Hz, with a zero-order hold of the
    torques (INF: continuous); delay: s, the sensing delay; min_force: N,
    the least normal force the sampled controller's eq. (13) asks of a
    sensed foot point (`walktune.sim.sampled`; unused when continuous);
    min_force_rate: N/s, the least force is min_force_rate / rate where
    that is less than min_force (a margin for the force's drift over one
    held period, vanishing as the rate rises; INF: min_force at every
    rate; `least_force`);
    contact_trigger: s, a contact event (an arrival the switches latch, or
    a change of the plant's held set) triggers an extra sample this long
    after it (each event re-arms it; 0: at once; INF, the default: none,
    only the periodic samples)."""

    rate: float = INF
    delay: float = 0.0
    min_force: float = 10.0
    min_force_rate: float = INF
    contact_trigger: float = INF

    @property
    def continuous(self) -> bool:
        return math.isinf(self.rate) and self.delay == 0.0

    def least_force(self, rate: float) -> float:
        """N: the least normal force eq. (13)'s QP asks of a sensed foot point at a controller rate (Hz):
        the lesser of min_force and min_force_rate / rate."""
        return min(self.min_force, self.min_force_rate / rate)


@dataclass(frozen=True)
class Sensors:
    """Sensor models. encoder_resolution: rad, the joint encoders'
    quantisation step (0: exact); angle_noise: rad and rate_noise: rad/s,
    standard deviations of the joint angle and rate noise; imu_angle_noise:
    rad and imu_rate_noise: rad/s, of the torso angle and rate (the IMU);
    contact_gap: m, a foot point's contact switch is on while the point is
    held, when it struck since the last sample, or, once on, while it stays
    within this of the ground (hysteresis); knee_gap: rad, a knee's alike at
    its stop; release_rate: m/s (rad/s at a knee), a switch kept on by its
    hysteresis reads off once its point leaves faster than this (the
    sampled controller's contact sensing; the continuous controller reads
    the held set itself); release_accel: m/s^2 (rad/s^2), the release rate
    is release_accel / rate where that is less than release_rate (a drift
    over one held period, vanishing as the rate rises; INF: release_rate at
    every rate; `release_at`)."""

    encoder_resolution: float = 0.0
    angle_noise: float = 0.0
    rate_noise: float = 0.0
    imu_angle_noise: float = 0.0
    imu_rate_noise: float = 0.0
    contact_gap: float = 0.001
    knee_gap: float = 0.0
    release_rate: float = 0.01
    release_accel: float = INF

    def release_at(self, rate: float) -> float:
        """m/s (rad/s at a knee): the release rate of the switches at a controller rate (Hz), the lesser of
        release_rate and release_accel / rate."""
        return min(self.release_rate, self.release_accel / rate)

    @property
    def exact(self) -> bool:
        return not any((self.encoder_resolution, self.angle_noise, self.rate_noise, self.imu_angle_noise,
                        self.imu_rate_noise))


@dataclass(frozen=True)
class RobotProfile:
    """A robot: its actuators, the controller's sampling, its sensors.

    name: the profile's name; description: text; actuators: `Actuators`;
    sampling: `Sampling`; sensors: `Sensors`; friction_mu: the ground's
    friction coefficient, 1 (INF: no slip, the paper's ground; the default
    of `walktune.simulate`'s friction, which a given one overrides); source: the file it was read from ('' when built in code).
    """

    name: str = "paper"
    description: str = ""
    actuators: Actuators = field(default_factory=Actuators)
    sampling: Sampling = field(default_factory=Sampling)
    sensors: Sensors = field(default_factory=Sensors)
    friction_mu: float = INF
    source: str = ""

    @property
    def has_actuator_model(self) -> bool:
        """True when any actuator limits, adds inertia or friction, or has a motor model."""
        return self.actuators != Actuators()

    @property
    def is_paper(self) -> bool:
        """True for the paper's world: no actuator model, a continuous
        controller on the exact state, a ground without slip."""
        return (not self.has_actuator_model and self.sampling.continuous and self.sensors.exact
                and math.isinf(self.friction_mu))

    def to_dict(self) -> dict:
        """Plain data in the file layout (INF as None): `robot_from_dict` reads it back to an equal profile."""
        def num(x: float):
            return None if math.isinf(x) else float(x)

        def actuator(a: Actuator) -> dict:
            out = {s.key: num(getattr(a, s.key)) for s in ACTUATOR}
            out["motor"] = None if a.motor is None else {s.key: float(getattr(a.motor, s.key)) for s in MOTOR}
            return out

        return {"name": self.name, "description": self.description,
                "actuators": {j: actuator(getattr(self.actuators, j)) for j in JOINTS},
                "sampling": {s.key: num(getattr(self.sampling, s.key)) for s in SAMPLING},
                "sensors": {s.key: num(getattr(self.sensors, s.key)) for s in SENSORS},
                "friction_mu": num(self.friction_mu)}

    @property
    def sampled(self) -> bool:
        """True when the controller is sampled, delayed or reads noisy or quantised sensors
        (the compiled driver's sampled controller, `walktune.sim.sampled`)."""
        return not (self.sampling.continuous and self.sensors.exact)

    def sampled_problem(self, *, terrain: str | None = None, model_error: bool = False) -> str | None:
        """Why this profile's sampled controller (or noisy sensors) cannot run on `terrain` (a spec) or
        with a wrong controller model, or None (also when it is not sampled): what the rollout refuses
        (`walktune.robot.sampling.sampled_world_problem`)."""
        return sampled_world_problem(terrain=terrain, model_error=model_error) if self.sampled else None

    def kernel_entries(self) -> dict[str, np.ndarray]:
        """The kernels' parameter entries of the actuators (`walktune.plant.layout.P`), six values each in
        the order of u: u_max (N m), w_noload (rad/s), rotor (kg m^2), visc (N m s/rad), coulomb (N m),
        copper (W/(N m)^2). The paper's values (inf, inf, 0, 0, 0, 0) leave every kernel output unchanged."""
        acts = self.actuators.per_joint()
        return {"u_max": np.array([a.peak_torque for a in acts]),
                "w_noload": np.array([a.no_load_speed for a in acts]),
                "rotor": np.array([a.rotor_inertia for a in acts]),
                "visc": np.array([a.viscous for a in acts]),
                "coulomb": np.array([a.coulomb for a in acts]),
                "copper": np.array([a.copper for a in acts])}

    def check_actuation(self, actuation: str, *, where: str = "") -> None:
        """A one-line ConfigError when the profile cannot apply under `actuation` ('ideal': Q_d drives the
        model directly, there are no joint torques to limit), or asks for a sampling it cannot run.
        where: how the message names the profile (default 'robot NAME')."""
        where = where or f"robot {self.name}"
        if str(actuation) == "ideal" and (self.has_actuator_model or self.sampled):
            raise ConfigError(f"{where}: actuation = 'ideal': a robot profile with actuator limits, "
                              "inertia, friction, motors or a sampled controller needs joint torques: use "
                              "actuation 'joints'")
        problem = sampling_problem(self.sampling.rate, self.sampling.delay)
        if problem is None and not self.sensors.exact and math.isinf(self.sampling.rate):
            problem = "noisy or quantised sensors need a sampled controller (a finite sampling.rate)"
        if problem is not None:
            raise ConfigError(f"{where}: sampling.delay = {self.sampling.delay!r}: {problem}")


def _number(f: Fields, spec: Spec) -> float:
    """One field of a spec table: a number within its bounds, or null where allowed (-> the "none" value)."""
    if spec.key not in f:
        if spec.default is None and not spec.nullable:
            raise f.error(spec.key, "missing (required)")
        return INF if spec.default is None else spec.default
    raw = f.raw(spec.key)
    if raw is None:
        if not spec.nullable:
            raise f.error(spec.key, f"expected a number ({spec.unit}), got nothing", raw)
        return INF
    value = f.number(spec.key, hint=spec.unit)
    unit = f" {spec.unit}" if spec.unit != "1" else ""
    if spec.lo_strict and value <= spec.lo:
        raise f.error(spec.key, f"must be > {spec.lo:g}{unit} ({spec.doc})", raw)
    if value < spec.lo:
        raise f.error(spec.key, f"must be >= {spec.lo:g}{unit} (a negative value has no meaning: {spec.doc})", raw)
    if spec.hi is not None and value > spec.hi:
        raise f.error(spec.key, f"must be <= {spec.hi:g}{unit} ({spec.doc})", raw)
    return value


def _section(f: Fields, specs: tuple[Spec, ...]) -> dict[str, float]:
    f.check_keys([s.key for s in specs])
    return {s.key: _number(f, s) for s in specs}


def _actuator(f: Fields) -> Actuator:
    f.check_keys([s.key for s in ACTUATOR] + ["motor"])
    values = {s.key: _number(f, s) for s in ACTUATOR}
    if math.isinf(values["peak_torque"]) and not math.isinf(values["no_load_speed"]):
        raise f.error("no_load_speed", "a torque-speed limit needs a finite peak_torque", f.raw("no_load_speed"))
    motor = None
    if "motor" in f and f.raw("motor") is not None:
        motor = Motor(**_section(f.mapping("motor"), MOTOR))
    return Actuator(**values, motor=motor)


def robot_from_dict(data, source: str) -> RobotProfile:
    """A `RobotProfile` from a loaded YAML mapping (`source`: the file name for errors)."""
    f = Fields(data, source)
    f.check_keys(_TOP_KEYS, required=("name", "actuators"))
    name = f.string("name")
    description = f.string("description", default="")
    acts = f.mapping("actuators")
    acts.check_keys(JOINTS, required=JOINTS)
    actuators = Actuators(**{j: _actuator(acts.mapping(j)) for j in JOINTS})
    sampling = Sampling(**_section(f.mapping("sampling"), SAMPLING)) if "sampling" in f else Sampling()
    sensors = Sensors(**_section(f.mapping("sensors"), SENSORS)) if "sensors" in f else Sensors()
    top = {s.key: _number(f, s) for s in TOP}
    return RobotProfile(name=name, description=description, actuators=actuators, sampling=sampling,
                        sensors=sensors, friction_mu=top["friction_mu"], source=source)


def packaged_robot_names() -> list[str]:
    """The names of the packaged profiles (file stems of walktune/data/robots), sorted."""
    return sorted(p.stem for p in data_file("robots").glob("*.yaml"))


def robot_path(name_or_path: str | os.PathLike) -> Path:
    """The file of a packaged profile name, or the path itself (a ConfigError for an unknown bare name)."""
    text = os.fspath(name_or_path)
    path = Path(text)
    if path.suffix in (".yaml", ".yml") or os.sep in text or "/" in text or path.exists():
        return path
    names = packaged_robot_names()
    if text not in names:
        raise ConfigError(f"robot {show_value(text)}: no such packaged profile (known: {', '.join(names)}) and "
                          f"no such file{did_you_mean(text, names)}")
    return data_file("robots", f"{text}.yaml")


def load_robot(name_or_path: str | os.PathLike | RobotProfile | None = None) -> RobotProfile:
    """A robot profile: a packaged name ('paper', 'human_scale'), a YAML path, or a profile as it is
    (None: 'paper'). One ConfigError line for any problem."""
    if isinstance(name_or_path, RobotProfile):
        return name_or_path
    path = robot_path("paper" if name_or_path is None else name_or_path)
    return robot_from_dict(load_yaml(path), str(name_or_path if name_or_path is not None else path))
