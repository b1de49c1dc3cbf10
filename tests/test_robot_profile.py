"""Robot profiles (walktune.robot): the schema, the packaged profiles, one-line errors for bad input."""
from __future__ import annotations

import math

import pytest
import yaml

from walktune.config import data_file
from walktune.errors import ConfigError
from walktune.robot import load_robot, packaged_robot_names, robot_from_dict
from walktune.robot.schema import ACTUATOR, MAX_DELAY_S, MOTOR, SAMPLING, SENSORS


def test_packaged_profiles():
    assert {"paper", "human_scale"} <= set(packaged_robot_names())
    paper = load_robot("paper")
    assert paper.is_paper and not paper.has_actuator_model
    assert load_robot(None) == paper.__class__(**{**paper.__dict__, "source": load_robot(None).source})
    entries = paper.kernel_entries()
    assert set(entries) == {"u_max", "w_noload", "rotor", "visc", "coulomb", "copper"}
    assert all(math.isinf(v) for v in entries["u_max"])
    assert all(v == 0 for k in ("rotor", "visc", "coulomb", "copper") for v in entries[k])


def test_human_scale_values_follow_their_sources():
    """The peak torques are Winter's moments (N m/kg) x 75 kg x the stated 1.5 margin; the copper
    coefficient is R / (k_t G)^2 of the motor fields."""
    h = load_robot("human_scale")
    assert not h.is_paper and h.has_actuator_model
    a = h.actuators
    assert a.hip.peak_torque == pytest.approx(1.0 * 75 * 1.5, abs=0.6)
    assert a.knee.peak_torque == pytest.approx(1.0 * 75 * 1.5, abs=0.6)
    assert a.ankle.peak_torque == pytest.approx(1.6 * 75 * 1.5, abs=0.6)
    m = a.hip.motor
    assert a.hip.copper == pytest.approx(m.resistance / (m.torque_constant * m.gear_ratio) ** 2)
    # reflected rotor inertia I_rotor G^2 with the stated 1.2e-5 kg m^2 rotor
    assert a.hip.rotor_inertia == pytest.approx(1.2e-5 * a.hip.motor.gear_ratio ** 2, rel=0.01)
    assert a.ankle.rotor_inertia == pytest.approx(1.2e-5 * a.ankle.motor.gear_ratio ** 2, rel=0.01)
    e = h.kernel_entries()
    assert list(e["u_max"]) == [113, 113, 180, 113, 113, 180]


def test_every_packaged_value_has_a_unit_comment():
    """Every numeric line of the packaged profiles carries a comment (its unit and source)."""
    for name in packaged_robot_names():
        for line in data_file("robots", f"{name}.yaml").read_text().splitlines():
            body = line.split("#")[0]
            if ":" in body and not body.startswith(("name:", "description:")) and any(ch.isdigit() for ch in body.split(":", 1)[1]) and "{" not in body:
                assert "#" in line, f"{name}.yaml: {line.strip()!r} has no unit comment"


def _write(tmp_path, data) -> str:
    path = tmp_path / "bot.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def _human(tmp_path):
    return yaml.safe_load(data_file("robots", "human_scale.yaml").read_text())


def test_a_file_round_trips(tmp_path):
    assert load_robot(_write(tmp_path, _human(tmp_path))).actuators == load_robot("human_scale").actuators


@pytest.mark.parametrize("edit, field, value", [
    (lambda d: d["actuators"].pop("knee"), "actuators.knee", None),
    (lambda d: d["actuators"]["hip"].__setitem__("peak_torque", -5), "actuators.hip.peak_torque", "-5"),
    (lambda d: d["actuators"]["ankle"].__setitem__("viscous", -0.1), "actuators.ankle.viscous", "-0.1"),
    (lambda d: d.__setitem__("sampling", {"rate": 0, "delay": 0}), "sampling.rate", "0"),
    (lambda d: d.__setitem__("sampling", {"rate": 1000, "delay": 0.5}), "sampling.delay", "0.5"),
    (lambda d: d.__setitem__("sampling", {"rate": 1000, "min_force": -1}), "sampling.min_force", "-1"),
    (lambda d: d.__setitem__("sampling", {"rate": 1000, "min_force_rate": -1}), "sampling.min_force_rate", "-1"),
    (lambda d: d.__setitem__("sampling", {"rate": 1000, "contact_trigger": -0.001}), "sampling.contact_trigger",
     "-0.001"),
    (lambda d: d.__setitem__("sampling", {"rate": 1000, "contact_trigger": 1}), "sampling.contact_trigger", "1"),
    (lambda d: d.__setitem__("sensors", {"release_accel": -1}), "sensors.release_accel", "-1"),
    (lambda d: d["actuators"]["hip"].__setitem__("peak_torqe", 100), "actuators.hip.peak_torqe", None),
    (lambda d: d.__setitem__("sensor", {}), "sensor", None),
    (lambda d: d["actuators"]["hip"]["motor"].__setitem__("gear_ratio", 0), "actuators.hip.motor.gear_ratio", "0"),
    (lambda d: d["actuators"]["hip"].__setitem__("peak_torque", "lots"), "actuators.hip.peak_torque", "'lots'"),
    (lambda d: d["actuators"]["hip"].__setitem__("peak_torque", None), "actuators.hip.no_load_speed", "10"),
])
def test_bad_input_is_one_line_naming_file_field_value(tmp_path, edit, field, value):
    data = _human(tmp_path)
    edit(data)
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_robot(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(path + ": ") and field in msg, msg
    if value is not None:
        assert f"{field} = {value}" in msg, msg


def test_unknown_key_suggests_the_close_one(tmp_path):
    data = _human(tmp_path)
    data["actuators"]["hip"]["peak_torqe"] = 100
    with pytest.raises(ConfigError, match="did you mean peak_torque"):
        load_robot(_write(tmp_path, data))


def test_unknown_name_lists_the_packaged_ones():
    with pytest.raises(ConfigError, match="did you mean human_scale"):
        load_robot("human_scal")


def test_schema_bounds_are_data():
    """Every spec has a unit, and the delay bound is the schema's MAX_DELAY_S."""
    for spec in ACTUATOR + MOTOR + SAMPLING + SENSORS:
        assert spec.unit and spec.doc
    assert [s.hi for s in SAMPLING if s.key == "delay"] == [MAX_DELAY_S]


@pytest.mark.parametrize("args, needle", [
    (["simulate", "--gains", "table2", "--duration", "0.2", "--robot", "human_scal"], "did you mean human_scale"),
    (["simulate", "--duration", "0.2", "--robot", "human_scale", "--actuation", "ideal"], "actuation = 'ideal'"),
    (["push", "--robot", "human_scale", "--actuation", "both", "--sim-duration", "3", "--at", "1", "--force", "50",
      "--window", "1"], "actuation = 'ideal'"),
    (["uncertainty", "--robot", "human_scale", "--actuation", "ideal"], "actuation = 'ideal'"),
    (["stability", "--robot", "human_scale", "--actuation", "ideal"], "actuation = 'ideal'"),
    (["compare", "table2", "--robot", "human_scale", "--actuation", "ideal"], "actuation = 'ideal'"),
    (["compare", "table2", "--robot", "human_scale", "--stability"], "--stability"),
    (["animate", "--robot", "missing.yaml", "--out", "x.gif"], "missing.yaml"),
    (["optimize", "--robot", "human_scale", "--speed", "0.8", "--out", "o.yaml"], "optimize cannot apply"),
])
def test_cli_bad_robot_is_one_line_exit_2(capsys, tmp_path, monkeypatch, args, needle):
    from walktune.cli import main

    monkeypatch.chdir(tmp_path)
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err, err


def test_cli_robot_file_with_a_pipeline_too_long_is_one_line(capsys, tmp_path):
    """A delay that keeps more samples in flight than the driver's FIFO holds: one line, exit 2."""
    from walktune.cli import main

    data = yaml.safe_load(data_file("robots", "human_scale.yaml").read_text())
    data["sampling"] = {"rate": 20000, "delay": 0.25}
    path = _write(tmp_path, data)
    assert main(["simulate", "--duration", "0.2", "--robot", path]) == 2
    err = capsys.readouterr().err.strip()
    assert "sampling.delay = 0.25" in err and "in flight" in err and "\n" not in err, err


def test_the_least_force_scales_with_the_period_when_a_rate_is_given(tmp_path):
    """min_force_rate (N/s) over the controller rate replaces min_force (N) in the driver's samp; null keeps
    min_force at every rate; the triggered sample's latency reaches samp (null: -1, none)."""
    from walktune.sim.sampled import SAMP, samp_vector

    data = _human(tmp_path)
    data["sampling"] = {"rate": 4000, "min_force": 7, "min_force_rate": 2e4, "contact_trigger": 1e-4}
    robot = load_robot(_write(tmp_path, data))
    assert robot.sampling.least_force(4000.0) == 5.0 and robot.sampling.contact_trigger == 1e-4
    samp = samp_vector(robot, 0)
    assert samp[SAMP.index("min_force")] == 5.0 and samp[SAMP.index("trigger")] == 1e-4
    assert robot_from_dict(robot.to_dict(), "again").sampling == robot.sampling
    data["sampling"] = {"rate": 4000, "min_force": 7}
    plain = load_robot(_write(tmp_path, data))
    samp = samp_vector(plain, 0)
    assert samp[SAMP.index("min_force")] == 7.0 and samp[SAMP.index("trigger")] == -1.0


def test_the_release_rate_scales_with_the_period_when_an_acceleration_is_given(tmp_path):
    """release_accel (m/s^2) over the rate, where less than release_rate (m/s), is the switches' release
    rate in the driver's samp; null keeps release_rate at every rate."""
    from walktune.sim.sampled import SAMP, samp_vector

    data = _human(tmp_path)
    data["sampling"] = {"rate": 4000}
    data["sensors"] = {"release_rate": 0.01, "release_accel": 10}
    robot = load_robot(_write(tmp_path, data))
    assert robot.sensors.release_at(4000.0) == 0.0025 and robot.sensors.release_at(250.0) == 0.01
    assert samp_vector(robot, 0)[SAMP.index("release_rate")] == 0.0025
    assert robot_from_dict(robot.to_dict(), "again").sensors == robot.sensors
    data["sensors"] = {"release_rate": 0.01}
    plain = load_robot(_write(tmp_path, data))
    assert samp_vector(plain, 0)[SAMP.index("release_rate")] == 0.01
    assert robot_from_dict(plain.to_dict(), "again").sensors == plain.sensors
