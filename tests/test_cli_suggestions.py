"""A mistyped option, subcommand or choice: one line naming the closest valid one, exit status 2."""
from __future__ import annotations

import subprocess
import sys

import pytest

from walktune import cli


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["tune", "studies/quickstart.yaml", "--trials", "10"],
         "walktune tune: error: unrecognized arguments: --trials; did you mean --n-trials?"),
        (["simulate", "--durration", "3"], "walktune simulate: error: unrecognized arguments: --durration;"
                                           " did you mean --duration?"),
        (["compare", "a.yaml", "--target_speed", "0.8"],
         "walktune compare: error: unrecognized arguments: --target_speed; did you mean --target-speed?"),
        (["library", "studies/speed_library.yaml", "--plott=docs"],
         "walktune library: error: unrecognized arguments: --plott; did you mean --plot?"),
        (["stability", "--basin-sampels", "3"], "did you mean --basin-samples?"),
        (["simulat"], "invalid choice: 'simulat' (choose from"),
        (["simulate", "--actuation", "joint"], "invalid choice: 'joint' (choose from 'joints', 'ideal');"
                                               " did you mean joints?"),
    ],
)
def test_a_near_miss_names_the_closest_valid_name(capsys, argv, expected):
    code = cli.main(argv)
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert err.count("\n") == 1, err
    assert expected in err
    if argv == ["simulat"]:
        assert "did you mean simulate?" in err


@pytest.mark.parametrize("argv", [["simulate", "--foo"], ["--foo", "simulate"], ["tune", "x.yaml", "--zzz=1"]])
def test_an_unknown_option_with_no_near_miss_has_no_suggestion(capsys, argv):
    assert cli.main(argv) == 2
    err = capsys.readouterr().err
    assert "unrecognized arguments: --" in err and "did you mean" not in err and err.count("\n") == 1


def test_negative_numbers_are_still_values(capsys):
    # an option value like -5 is not an unknown option (nothing to suggest, nothing rejected)
    assert cli.main(["simulate", "--slope", "-5", "--duration", "0"]) == 2
    assert "argument --duration: expected a number > 0" in capsys.readouterr().err


def test_the_command_exits_2_with_the_suggestion():
    done = subprocess.run([sys.executable, "-c", "import sys; from walktune.cli import main; sys.exit(main())", "tune", "studies/quickstart.yaml", "--trials", "10"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr == ("walktune tune: error: unrecognized arguments: --trials; did you mean --n-trials?"
                           " (see 'walktune tune --help')\n")
