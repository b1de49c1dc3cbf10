"""`walktune reproduce`, `push`, `uncertainty` (and `sweep`) end to end on tiny settings; bad input exits 2."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from walktune import cli
from walktune.cli import sweep as sweep_cli
from walktune.errors import ConfigError


def run_main(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def run_sweep(capsys, *argv):
    """`walktune sweep` through its own parser, handled as cli.main handles a
    subcommand (until `sweep` is in cli.SUBCOMMANDS)."""
    if "sweep" in cli.SUBCOMMANDS:
        return run_main(capsys, "sweep", *argv)
    parser = cli._Parser(prog="walktune")
    sweep_cli.register(parser.add_subparsers(dest="command"))
    try:
        args = parser.parse_args(["sweep", *argv])
        code = args.func(args)
    except SystemExit as exc:
        code = exc.code
    except ConfigError as exc:
        cli._print_error(exc)
        code = 2
    out, err = capsys.readouterr()
    return code, out, err


def test_help_of_the_subcommands(capsys):
    for name, options in (("reproduce", ("--only", "--out", "--modes", "--quick", "--workers")),
                          ("push", ("--gains", "--initial", "--force", "--push-duration", "--at", "--actuation",
                                    "--sim-duration", "--window")),
                          ("uncertainty", ("--trials", "--sigma", "--seed", "--workers", "--actuation"))):
        code, out, _ = run_main(capsys, name, "--help")
        assert code == 0
        for option in options:
            assert option in out, (name, option)


@pytest.mark.slow  # about 1.4 s in the fast tier's measured run
def test_reproduce_quick_one_experiment(capsys, tmp_path):
    out_dir = tmp_path / "rep"
    code, out, err = run_main(capsys, "reproduce", "--quick", "--only", "speeds", "--modes", "joints",
                              "--workers", "1", "--out", str(out_dir), "--no-progress")
    assert code == 0, err
    assert "REPORT.md" in out
    text = (out_dir / "REPORT.md").read_text()
    assert "| experiment | paper's figure | paper | ours, joints | verdict |" in text
    assert (out_dir / "fig4_joints.png").is_file() and (out_dir / "fig7_joints.png").is_file()
    assert set(json.loads((out_dir / "summary.json").read_text())["speeds"]) == {"slow/joints", "normal/joints",
                                                                                  "fast/joints"}


def test_push_end_to_end(capsys, tmp_path):
    code, out, err = run_main(capsys, "push", "--initial", "fig4", "--force", "150", "--push-duration", "0.1",
                              "--at", "0.3", "--sim-duration", "0.8", "--window", "0.3", "--actuation", "ideal",
                              "--workers", "1", "--json", "--out", str(tmp_path))
    assert code == 0, err
    assert "deprecated" not in err
    data = json.loads(out)
    (row,) = data["runs"]
    assert row["force"] == 150 and row["at"] == 0.3 and row["impulse"] == pytest.approx(15.0)
    assert row["mode"] == "ideal" and row["window"] == [0.5, 0.8]
    assert isinstance(row["recovered"], bool)
    assert (tmp_path / "push.png").is_file() and json.loads((tmp_path / "push.json").read_text()) == data


def test_push_old_duration_spelling_still_works_and_says_it_is_deprecated(capsys):
    argv = ("push", "--initial", "fig4", "--force", "150", "--at", "0.3", "--sim-duration", "0.8", "--window", "0.3",
            "--actuation", "ideal", "--workers", "1", "--json")
    code, new, err_new = run_main(capsys, *argv, "--push-duration", "0.1")
    assert code == 0 and "deprecated" not in err_new
    code, old, err_old = run_main(capsys, *argv, "--duration", "0.1")
    assert code == 0
    assert "--duration is deprecated, use --push-duration" in err_old
    (row_new,), (row_old,) = json.loads(new)["runs"], json.loads(old)["runs"]
    assert row_old["duration"] == row_new["duration"] == 0.1
    assert row_old["impulse"] == pytest.approx(15.0) and row_old["spread"] == row_new["spread"]


def test_uncertainty_end_to_end(capsys):
    argv = ("uncertainty", "--trials", "2", "--sigma", "0.1", "--seed", "7", "--sim-duration", "0.4",
            "--actuation", "ideal", "--workers", "1", "--json")
    code, out, err = run_main(capsys, *argv)
    assert code == 0, err
    data = json.loads(out)
    d = data["modes"]["ideal"]
    assert d["trials"] == 2 and d["walked"] + d["stalled"] + d["falls"] == 2
    assert len(set(d["seeds"])) == 2 and d["model_error_applied"] is True
    code, again, _ = run_main(capsys, *argv)
    assert code == 0 and json.loads(again)["modes"]["ideal"]["seeds"] == d["seeds"]  # seeded


def test_sweep_end_to_end(capsys):
    code, out, err = run_sweep(capsys, "--grid", "k_d2@1=600,800", "--sim-duration", "0.4", "--actuation",
                               "ideal", "--workers", "1", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert [p["k_d2@1"] for p in data["points"]] == [600, 800] and "ideal" in data["range"]


@pytest.mark.parametrize("argv, message", [
    (("reproduce", "--only", "speeds,figs"), "unknown experiment 'figs'"),
    (("reproduce", "--modes", "robot"), "unknown mode 'robot'"),
    (("reproduce", "--workers", "0"), "expected a whole number >= 1"),
    (("reproduce", "--trials", "x"), "expected a whole number"),
    (("push", "--force", "0"), "--force 0"),
    (("push", "--at", "24.9"), "must end before --sim-duration"),
    (("push", "--window", "22"), "--window 22"),
    (("push", "--push-duration", "-1"), "expected a number > 0"),
    (("push", "--duration", "-1"), "expected a number > 0"),
    (("push", "--workers", "0"), "expected a whole number >= 1"),
    (("sweep", "--grid", "th_b=85", "--workers", "0"), "expected a whole number >= 1"),
    (("push", "--gains", "no/such/gains.yaml"), "no/such/gains.yaml"),
    (("push", "--initial", "fig9"), "unknown initial state"),
    (("push", "--actuation", "robot"), "invalid choice"),
    (("uncertainty", "--trials", "0"), "expected a whole number >= 1"),
    (("uncertainty", "--sigma", "-0.1"), "expected a number >= 0"),
    (("uncertainty", "--sigma", "2"), "--sigma 2"),
    (("uncertainty", "--sim-duration", "nan"), "finite"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, tmp_path, argv, message):
    code, out, err = run_main(capsys, *argv, *(("--out", str(tmp_path / "o")) if argv[0] == "reproduce" else ()))
    assert code == 2
    assert err.count("\n") == 1 and message in err, err
    assert "Traceback" not in err and not (tmp_path / "o").exists()


def test_reproduce_out_must_be_a_folder(capsys, tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    code, _, err = run_main(capsys, "reproduce", "--quick", "--out", str(target))
    assert code == 2 and "not a directory" in err and err.count("\n") == 1


@pytest.mark.parametrize("argv, message", [
    ((), "--grid: give at least one axis"),
    (("--grid", "k_d2@1"), "expected NAME=START:STOP:STEP"),
    (("--grid", "k_d2@9=1,2"), "unknown gain name"),
    (("--grid", "k_d2@1=-5,10"), "k_d2@1"),
    (("--grid", "k_d2@1=0:100000:1"), "at most"),
])
def test_sweep_bad_input(capsys, argv, message):
    code, _, err = run_sweep(capsys, *argv)
    assert code == 2 and message in err and err.count("\n") == 1, err


def test_help_imports_nothing_heavy():
    """--help of the experiment subcommands (and sweep's registration) loads no numpy, casadi, matplotlib."""
    code = (
        "import sys, argparse\n"
        "from walktune.cli import main\n"
        "for name in ('reproduce', 'push', 'uncertainty'):\n"
        "    assert main([name, '--help']) == 0\n"
        "from walktune.cli import sweep\n"
        "sweep.register(argparse.ArgumentParser().add_subparsers())\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'casadi', 'matplotlib', 'scipy'})\n"
        "print('HEAVY', heavy, file=sys.stderr)\n"
        "sys.exit(1 if heavy else 0)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.slow  # about 7 s in the full run
def test_sweep_says_why_each_point_was_rejected(capsys):
    """Each point's verdict agrees with criteria.is_stable and its reason
    carries the judged number; the summary counts match the points."""
    import re

    from walktune.stability.criteria import PERIODIC_SPREAD, stride_spread
    from walktune.experiments.speed_range import REJECTIONS, Sweep, judged_window, run_speed_range

    grid = ("k_d2@1", ("k_d2@1",), (700.0, 800.0, 1200.0))
    res = run_speed_range(("joints",), (Sweep("k_d2@1", (grid,)),), "normal", 10.0, workers=2)
    a, b = judged_window(10.0)
    for p in res.points:
        assert (p.kind == "stable") == p.stable and p.kind in ("stable", *REJECTIONS)
        if p.summary.status != "walking":
            assert p.kind in ("fell", "stalled") and f"{p.summary.t_end:.2f} s" in p.reason
            continue
        spread = stride_spread(p.summary.strikes, a, b)
        if p.kind == "too few strides":
            assert spread != spread  # NaN: fewer than 3 right heel strikes
        else:
            shown = float(re.search(r"stride spread ([0-9.e+-]+)", p.reason).group(1))
            assert shown == pytest.approx(spread, rel=1e-2)
            assert (spread > PERIODIC_SPREAD) == (p.kind == "spread too large")
    code, out, err = run_sweep(capsys, "--grid", "k_d2@1=700,800,1200", "--sim-duration", "10", "--actuation",
                               "joints", "--workers", "2")
    assert code == 0, err
    lines = out.strip().splitlines()
    assert len(lines) == 4
    for line, p in zip(lines, res.points):
        assert f": {p.kind} (" in line or line.endswith(f"{p.kind} ({p.reason})"), line
    walked_rejected = sum(p.summary.status == "walking" and not p.stable for p in res.points)
    summary = lines[-1]
    if walked_rejected:
        assert f"{walked_rejected} walked but" in summary
    for kind, n in res.rejections("joints").items():
        assert f"{n} {kind}" in summary
    assert f"({sum(p.stable for p in res.points)} of 3 points)" in summary


@pytest.mark.parametrize("argv", [
    ["push", "--gains", "v0.81", "--at", "1", "--sim-duration", "3", "--window", "1", "--workers", "1"],
    ["sweep", "--gains", "v0.81", "--grid", "k_d2@1=700:800:100", "--sim-duration", "2", "--workers", "1"],
])
def test_a_run_that_raised_is_an_error_with_exit_1_never_a_verdict(monkeypatch, capsys, argv):
    """push and sweep, like reproduce and uncertainty: a rollout that raised prints what was measured, then one
    stderr line naming it, and exits 1 (an error, never a fall or a recovery verdict)."""
    import walktune.batch.runner as runner

    real = runner._execute

    def flaky(task):  # the pushed run, and the sweep's second point, raise
        if task.pushes or "800" in task.label:
            raise RuntimeError("a stand-in failure")
        return real(task)
    monkeypatch.setattr(runner, "_execute", flaky)
    assert cli.main(argv) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("walktune: error: 1 runs raised (errors, not falls): ") and \
        err[-1].endswith("RuntimeError: a stand-in failure"), err
