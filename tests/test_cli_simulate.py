"""The CLI skeleton and `walktune simulate`: parsing, validation, output."""
from __future__ import annotations

import argparse
import json
import math
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from walktune import cli
from walktune.cli import _common
from walktune.config import repo_configs_dir
from walktune.errors import ConfigError, SimulationError

TABLE2 = str(repo_configs_dir() / "gains" / "table2.yaml")
HEAVY = ("numpy", "casadi", "matplotlib", "optuna", "scipy", "yaml")


def run_main(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_help_lists_simulate(capsys):
    code, out, _ = run_main(capsys, "--help")
    assert code == 0
    assert "simulate" in out and "usage: walktune" in out
    code, out, _ = run_main(capsys, "simulate", "--help")
    assert code == 0
    for option in ("--gains", "--initial", "--duration", "--actuation", "--slope", "--dt", "--push", "--json",
                   "--out", "--biped"):
        assert option in out


def test_version(capsys):
    code, out, _ = run_main(capsys, "--version")
    assert code == 0 and out.startswith("walktune ")


def test_one_version_everywhere():
    """pyproject.toml reads the version from walktune.version: the installed metadata, the package and the
    installed `walktune --version` (a real process) all say the same."""
    import importlib.metadata

    import walktune
    from walktune.version import __version__

    assert walktune.__version__ == __version__
    assert importlib.metadata.version("walktune") == __version__
    script = shutil.which("walktune")  # the installed console script
    assert script, "walktune is not installed (pip install -e .)"
    out = subprocess.run([script, "--version"], capture_output=True, text=True, check=True)
    assert out.stdout == f"walktune {__version__}\n"
    import tomllib

    pyproject = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())
    assert "version" not in pyproject["project"] and pyproject["project"]["dynamic"] == ["version"]
    assert pyproject["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "walktune.version.__version__"}


def test_no_command_is_a_usage_error(capsys):
    code, _, err = run_main(capsys)
    assert code == 2
    assert err.count("\n") == 1 and "required: COMMAND" in err


def test_help_imports_nothing_heavy():
    code = (
        "import sys\n"
        "from walktune.cli import main\n"
        "assert main(['--help']) == 0\n"
        "assert main(['simulate', '--help']) == 0\n"
        f"heavy = sorted({{m.split('.')[0] for m in sys.modules}} & set({HEAVY!r}))\n"
        "print('HEAVY', heavy, file=sys.stderr)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "HEAVY []" in proc.stderr


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--duration", "0"], "argument --duration: expected a number > 0, got '0'"),
        (["--duration", "-1"], "argument --duration: expected a number > 0, got '-1'"),
        (["--duration", "nan"], "argument --duration: expected a finite number, got 'nan'"),
        (["--duration", "inf"], "argument --duration: expected a finite number, got 'inf'"),
        (["--duration", "ten"], "argument --duration: expected a number, got 'ten'"),
        (["--dt", "-0.001"], "argument --dt: expected a number > 0, got '-0.001'"),
        (["--dt", "0"], "argument --dt: expected a number > 0"),
        (["--dt", "NaN"], "argument --dt: expected a finite number"),
        (["--slope", "nan"], "argument --slope: expected a finite number"),
        (["--actuation", "magic"], "argument --actuation: invalid choice: 'magic'"),
        (["--push", "5:0.2"], "argument --push: expected T:DUR:FX or T:DUR:FX:FY"),
        (["--push", "5:0.2:x"], "argument --push: '5:0.2:x': FX = 'x' is not a number"),
        (["--push", "5:0:200"], "the push duration must be > 0"),
        (["--push=-1:0.2:200"], "the push cannot start before t = 0"),
        (["--push", "5:0.2:nan"], "FX = 'nan' is not a finite number"),
        (["--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_arguments_are_one_line_usage_errors(capsys, tmp_path, argv, expected):
    out_dir = tmp_path / "out"
    code, out, err = run_main(capsys, "simulate", *argv, "--out", str(out_dir))
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1, err
    assert re.match(r"^walktune( simulate)?: error: ", err)
    assert expected in err
    assert not out_dir.exists()


def bad_gain_file(tmp_path):
    path = tmp_path / "bad_gains.yaml"
    path.write_text(open(TABLE2).read().replace("k_d2: 700", "k_d2: '700'"))
    return str(path)


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--initial", "fig7"], "--initial 'fig7': unknown initial state; known: fig4, fig5, fig6"),
        (["--gains", "no/such/gains.yaml"], "no/such/gains.yaml: file not found"),
        (["--gains", "BAD"], "bad_gains.yaml: states.1.k_d2 = '700': expected a number"),
        (["--biped", "no_such_biped.yaml"], "no_such_biped.yaml: file not found"),
        (["--slope", "60"], "--slope 60: expected a slope between -45 and 45 degrees"),
        (["--dt", "2", "--duration", "1"], "--dt 2: the step must be smaller than --duration 1"),
        (["--push", "12:0.2:200"], "--push 12:0.2:200: starts at or after the end of the run (--duration 10)"),
        (["--initial", "no_such_state.yaml"], "no_such_state.yaml: file not found"),
    ],
)
def test_bad_inputs_are_one_line_config_errors(capsys, tmp_path, argv, expected):
    argv = [bad_gain_file(tmp_path) if a == "BAD" else a for a in argv]
    out_dir = tmp_path / "out"
    code, out, err = run_main(capsys, "simulate", *argv, "--out", str(out_dir))
    assert code == 2
    assert out == ""
    assert err.count("\n") == 1, err
    assert err.startswith("walktune: error: ")
    assert expected in err
    assert not out_dir.exists()


def test_out_that_is_a_file(capsys, tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("x")
    code, _, err = run_main(capsys, "simulate", "--out", str(blocker))
    assert code == 2
    assert "exists and is not a directory" in err
    assert blocker.read_text() == "x"


def test_bad_input_fails_before_any_heavy_import(tmp_path):
    code = (
        "import sys\n"
        "from walktune.cli import main\n"
        f"rc = main(['simulate', '--initial', 'fig7', '--out', {str(tmp_path / 'out')!r}])\n"
        "print('RC', rc, 'casadi' in sys.modules, 'walktune.sim.simulator' in sys.modules, file=sys.stderr)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert "RC 2 False False" in proc.stderr, proc.stderr


def test_errors_of_a_subcommand_map_to_exit_status(capsys, monkeypatch):
    from walktune.cli import simulate

    def raiser(exc):
        def run(args):
            raise exc
        return run

    for exc, status, text in [
        (ConfigError("f.yaml: x = 1: bad\nsecond line"), 2, "walktune: error: f.yaml: x = 1: bad second line\n"),
        (SimulationError("the integrator failed"), 1, "walktune: error: the integrator failed\n"),
        (KeyboardInterrupt(), 130, "walktune: interrupted\n"),
    ]:
        monkeypatch.setattr(simulate, "run", raiser(exc))
        code, _, err = run_main(capsys, "simulate")
        assert (code, err) == (status, text)


def test_registry_registers_every_subcommand_in_order():
    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    assert tuple(sub.choices) == cli.SUBCOMMANDS
    listed = {p.stem for p in Path(cli.__file__).parent.glob("*.py") if not p.stem.startswith("_")}
    assert listed == set(cli.SUBCOMMANDS)  # no subcommand module left out of the list


def test_push_spec():
    assert _common.push_spec("5.1:0.2:200") == (5.1, 0.2, 200.0, 0.0)
    assert _common.push_spec("4:0.2:-200:10") == (4.0, 0.2, -200.0, 10.0)
    for text, message in [("-1:0.2:200", "'-1:0.2:200': the push cannot start before t = 0"),
                          ("5:0:200", "'5:0:200': the push duration must be > 0")]:
        with pytest.raises(argparse.ArgumentTypeError) as err:
            _common.push_spec(text)
        assert str(err.value) == message


def test_initial_from_a_yaml_file(tmp_path):
    path = tmp_path / "start.yaml"
    path.write_text("q: [0, 1.24, 1.5, 1.86, 1.86, 0, 1.23, 1.23, 0]\ncontact: [toe_r, heel_r]\n")
    spec, from_file = _common.resolve_initial(str(path))
    assert from_file and spec.name == "start" and spec.q[2] == 1.5 and spec.contact == ("toe_r", "heel_r")
    spec, from_file = _common.resolve_initial("fig6")
    assert not from_file and spec.q == (0, 1.25, 1.3, 1.75, 1.75, 0, 1.2, 1.2, 0)
    path.write_text("q: [0, 1]\n")
    with pytest.raises(ConfigError, match=r"start.yaml: q = \[0, 1\]: expected a list of 9 items, got 2"):
        _common.resolve_initial(str(path))


def test_run_inputs_convert_units():
    parser = argparse.ArgumentParser()
    _common.add_run_arguments(parser)
    args = parser.parse_args(["--slope", "5", "--push", "5.1:0.2:200", "--initial", "fig5", "--dt", "0.002"])
    inputs = _common.load_run_inputs(args)
    assert inputs.slope == pytest.approx(math.radians(5))
    assert inputs.gains.name == "speed_library_v0.81" and inputs.gains_path.name == "v0.81.yaml"  # the default gains
    assert inputs.initial.name == "fig5" and inputs.pushes == ((5.1, 0.2, 200.0, 0.0),)
    assert inputs.duration == 10.0 and inputs.dt == 0.002 and inputs.actuation == "joints"


def test_metrics_json_and_table():
    import numpy as np

    metrics = {"actuation": "joints", "speed": np.float64(0.81), "stability": float("nan"), "steps": np.int64(12),
               "status": "walking", "peak_torque": 150.123456, "cot_positive": float("inf")}
    text = _common.metrics_json(metrics, reason="")
    data = json.loads(text)
    assert list(data)[:2] == ["status", "reason"]
    assert data == {"status": "walking", "reason": "", "actuation": "joints", "speed": 0.81, "stability": None,
                    "steps": 12, "peak_torque": 150.123456, "cot_positive": None}
    assert "NaN" not in text and "Infinity" not in text
    table = _common.format_metrics({**metrics, "status": "fell"}, reason="torso too low at t = 3.2 s")
    lines = table.splitlines()
    assert lines[0].split(None, 1) == ["status", "fell (torso too low at t = 3.2 s)"]
    assert "speed" in table and "0.81 m/s" in table and "150.1 N m" in table
    assert any(line.split() == ["stability", "n/a"] for line in lines)
    assert len({line.index(line.split()[1]) for line in lines}) == 1  # values aligned in one column


def test_simulate_end_to_end_json_and_out(capsys, tmp_path):
    import numpy as np

    from walktune.sim.status import Status

    out_dir = tmp_path / "run"
    code, out, err = run_main(capsys, "simulate", "--gains", TABLE2, "--initial", "fig4", "--duration", "0.5",
                              "--json", "--out", str(out_dir))
    assert code == 0, err
    data = json.loads(out)
    assert data["status"] in tuple(Status)
    assert 0 < data["t_end"] <= 0.5 + 1e-9
    for key in ("speed", "cot_positive", "steps", "peak_torque", "impacts", "stride_spread"):
        assert key in data
    assert json.loads((out_dir / "metrics.json").read_text()) == data
    with np.load(out_dir / "trajectory.npz") as traj:
        n = traj["t"].shape[0]
        assert traj["q"].shape == (n, 9) and traj["qdot"].shape == (n, 9) and traj["u"].shape == (n, 6)
        assert traj["active"].shape == (n,) and traj["leg_states"].shape == (n, 2)
        assert traj["t"][-1] == pytest.approx(data["t_end"])
    assert (out_dir / "stick_figure.png").read_bytes()[:4] == b"\x89PNG"
    assert (out_dir / "gains.yaml").is_file()


def test_csv_and_plot_of_a_run_match_the_recorded_trajectory(capsys, tmp_path):
    import numpy as np
    from PIL import Image

    from walktune.sim.trajectory_table import COLUMN_UNITS, read_csv

    out_dir, csv_path, png = tmp_path / "run", tmp_path / "csv" / "run.csv", tmp_path / "run.png"
    code, out, err = run_main(capsys, "simulate", "--gains", "tuned_efficient", "--initial", "fig4",
                              "--duration", "3", "--out", str(out_dir), "--csv", str(csv_path), "--plot", str(png))
    assert code == 0, err
    assert f"wrote {csv_path}" in out and f"wrote {png}" in out
    assert (out_dir / "trajectory.csv").read_bytes() == csv_path.read_bytes()
    units, cols = read_csv(csv_path)
    assert list(units) == list(COLUMN_UNITS) and units == COLUMN_UNITS
    assert csv_path.read_text().splitlines()[0].startswith("t [s],x [m],y [m],th [rad],th1 [rad]")
    with np.load(out_dir / "trajectory.npz") as traj:
        recorded = {k: traj[k] for k in traj.files}
    # every column is the recorded array, to the last bit
    assert np.array_equal(cols["t"], recorded["t"])
    names_q = ["x", "y", "th", "th1", "th2", "th3", "th4", "th5", "th6"]
    assert np.array_equal(np.c_[[cols[n] for n in names_q]].T, recorded["q"])
    assert np.array_equal(np.c_[[cols["d" + n] for n in names_q]].T, recorded["qdot"])
    joints = ["hip_r", "knee_r", "ankle_r", "hip_l", "knee_l", "ankle_l"]
    assert np.array_equal(np.c_[[cols["u_" + j] for j in joints]].T, recorded["u"])
    points = ["toe_r", "heel_r", "toe_l", "heel_l"]
    forces = np.c_[[cols["fn_" + p] for p in points] + [cols["ft_" + p] for p in points]
                   + [cols["knee_r"], cols["knee_l"]]].T
    assert np.array_equal(forces, recorded["forces"])
    assert np.array_equal(cols["active"], recorded["active"])
    assert np.array_equal(np.c_[cols["leg_state_r"], cols["leg_state_l"]], recorded["leg_states"])
    # the forces are the contact forces: held points push (>= 0), free ones carry none
    held = (recorded["active"][:, None] >> np.arange(4)) & 1
    assert np.all(recorded["forces"][:, :4][held == 0] == 0) and recorded["forces"][:, :4].min() > -1e-3
    assert np.all(recorded["forces"][:, 4:8][held == 0] == 0)
    for path in (png, out_dir / "time_series.png"):
        with Image.open(path) as im:
            assert im.format == "PNG" and im.size == (800, 900)
            im.verify()
        with Image.open(path) as im:
            rgb = np.asarray(im.convert("RGB"), dtype=int)
        assert (np.abs(rgb - [214, 39, 40]).max(axis=2) < 40).sum() > 500   # the right leg's curves (tab:red)


def test_contact_forces_carry_the_weight():
    """Over a walking window the ground's normal forces average to the weight,
    less the share that the heel-strike impulses of eq. (5) carry."""
    import numpy as np

    import walktune as wt

    biped = wt.Biped.default()
    gains = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "tuned_efficient.yaml")
    res = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=8.0, touching=("heel_r", "toe_l"))
    assert res.status == "walking"
    sel = res.t >= 4.0
    t, fn = res.t[sel], res.forces[sel][:, :4].sum(axis=1)
    mean = float(np.sum(0.5 * (fn[1:] + fn[:-1]) * np.diff(t)) / (t[-1] - t[0]))
    weight = biped.params.M * biped.params.g
    assert 0.85 * weight < mean < weight


@pytest.mark.parametrize("argv, expected", [
    (["--plot", "run.jpg"], "--plot run.jpg: expected a .png file"),
    (["--csv", "."], "--csv .: is a directory"),
])
def test_csv_and_plot_bad_paths_fail_before_simulating(capsys, tmp_path, monkeypatch, argv, expected):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_main(capsys, "simulate", *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and expected in err, err
    assert not list(tmp_path.iterdir())


def test_the_default_walk_walks_and_a_fall_says_what_to_try(tmp_path, monkeypatch, capsys):
    """`walktune simulate` with no options walks (the library's v0.81 in joints, 10 s from fig4); Table II in
    joints falls there, and one stderr line says what to try (stdout stays the metrics, e.g. JSON)."""
    import json

    from walktune.cli import main

    monkeypatch.chdir(tmp_path)
    # no background compile of specialized kernels: its one notice (a cold cache's) is not what this checks
    monkeypatch.setenv("WALKTUNE_SPECIALIZE", "0")
    assert main(["simulate", "--json"]) == 0
    captured = capsys.readouterr()
    metrics = json.loads(captured.out)
    assert metrics["status"] == "walking" and metrics["t_end"] == 10.0 and 0.77 < metrics["speed"] < 0.83
    assert captured.err == ""
    assert main(["simulate", "--gains", "table2", "--json"]) == 0
    captured = capsys.readouterr()
    assert json.loads(captured.out)["status"] == "fell"
    assert captured.err == ("walktune: hint: table2 from fig4 in joints: fell: try --actuation ideal (where the paper's"
                            " gains walk), or a gain set tuned for joints: --gains v0.81 (the speed library's 0.81"
                            " m/s entry; v0.60 ... v1.20) or --gains tuned_efficient\n")
    assert main(["simulate", "--gains", "table2", "--actuation", "ideal", "--duration", "3"]) == 0
    assert capsys.readouterr().err == ""


def test_the_fall_hint_names_what_to_try_in_each_mode():
    from walktune.cli._hints import fall_hint

    assert fall_hint(status="walking", actuation="joints", gains_name="table2", initial="fig4") is None
    joints = fall_hint(status="stalled", actuation="joints", gains_name="mine", initial="fig6")
    assert joints.startswith("mine from fig6 in joints: stalled: try --actuation ideal, or a gain set tuned for"
                             " joints: --gains v0.81") and "\n" not in joints
    ideal = fall_hint(status="fell", actuation="ideal", gains_name="v0.81", initial="fig5")
    assert ideal == ("v0.81 from fig5 in ideal: fell: try another start (--initial fig4, fig5 or fig6), or --gains"
                     " table2, which walks from fig4 in ideal")
    # a joints set is not offered itself again: the other starts
    own = fall_hint(status="fell", actuation="joints", gains_name="v0.81", initial="fig6")
    assert own == "v0.81 from fig6 in joints: fell: try another start (--initial fig4 or --initial fig5), or --actuation ideal"
    assert "--gains" not in fall_hint(status="stalled", actuation="joints", gains_name="tuned_efficient", initial="fig4")
    # under a robot profile: the gait tuned for one, or the paper's actuators; the paper's world is no robot
    robot = fall_hint(status="fell", actuation="joints", gains_name="v0.81", initial="fig4", robot="human_scale")
    assert robot == ("v0.81 from fig4 in joints under robot human_scale: fell: try --gains robot_v0.81 (0.81 m/s,"
                     " tuned under robot human_scale), or leave out --robot (the paper's actuators)")
    tuned = fall_hint(status="fell", actuation="joints", gains_name="robot_v0.81", initial="fig6", robot="human_scale")
    assert "--gains" not in tuned and "--initial fig4 or fig5" in tuned
    assert fall_hint(status="fell", actuation="joints", gains_name="v0.81", initial="fig6", robot="paper") == own


def test_the_fall_hint_knows_the_packaged_robot_gait_and_the_profile(tmp_path, monkeypatch, capsys):
    """`simulate` names robot_v0.81 by its packaged name (its file is speeds_robot/v0.81.yaml) and the profile."""
    from walktune.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("WALKTUNE_SPECIALIZE", "0")  # no compile notice on stderr: only the hint is checked
    assert main(["simulate", "--gains", "robot_v0.81", "--robot", "human_scale", "--initial", "fig6",
                 "--duration", "3"]) == 0
    err = capsys.readouterr().err  # (a cold cache's compile notice may come first)
    hints = [line for line in err.splitlines() if line.startswith("walktune: hint: ")]
    assert len(hints) == 1 and hints[0].startswith("walktune: hint: robot_v0.81 from fig6 in joints under robot"
                                                   " human_scale: fell: try another start"), err
