"""The verdict of an exported gain set (walktune.tuning.verdict) and the infeasible-trial warning of export,
on the real simulator: a gain set that walks from fig4, fig5 and fig6, and Table II, which falls in joints."""
from __future__ import annotations

import re

import yaml

from walktune.cli import main
from walktune.config import data_file, resolve_gains_path
from walktune.controller.gains import Gains
from walktune.tuning.verdict import STRIDE_SPREAD_LIMIT, Verdict, export_verdict, format_verdict


def test_a_gait_that_walks_from_every_start_on_a_limit_cycle():
    verdict = export_verdict(Gains.from_yaml(resolve_gains_path("v0.81")), actuation="joints")
    assert verdict.walked == ("fig4", "fig5", "fig6") and verdict.ended == {}
    assert 0 < verdict.stride_spread <= STRIDE_SPREAD_LIMIT and verdict.limit_cycle
    assert 0.77 < verdict.speeds[0] <= verdict.speeds[1] < 0.83
    assert re.fullmatch(r"verdict: walks 10 s from fig4, fig5, fig6 in joints at 0\.\d{3}-0\.\d{3} m/s;"
                        r" stride_spread 0\.\d+ \(<= 0\.5: a limit cycle\)", format_verdict(verdict))


def test_table_two_in_joints_is_weak():
    verdict = export_verdict(Gains.from_yaml(resolve_gains_path("table2")), actuation="joints")
    assert "fig4" in verdict.ended and verdict.ended["fig4"][0] == "fell"
    assert abs(verdict.ended["fig4"][1] - 4.59) < 0.01  # README, Fig. 4: falls at 4.59 s
    line = format_verdict(verdict)
    assert line.startswith("verdict: WEAK: ") and "fell from fig4 at 4.59 s" in line


def test_the_line_says_when_the_walks_are_not_a_limit_cycle():
    line = format_verdict(Verdict("joints", ("fig4",), {"fig5": ("stalled", 10.0)}, 2.27, (0.78, 0.78)))
    assert line == ("verdict: WEAK: walks 10 s from fig4 in joints at 0.780 m/s; stalls from fig5;"
                    " stride_spread 2.27 (above 0.5: not a limit cycle)")
    assert format_verdict(Verdict("ideal", (), {s: ("fell", 1.0) for s in ("fig4", "fig5", "fig6")}, None)) == (
        "verdict: WEAK: walks from none of fig4, fig5, fig6 in ideal; fell from fig4 at 1.00 s, fell from fig5 at"
        " 1.00 s, fell from fig6 at 1.00 s")


def test_export_prints_the_verdict_and_warns_of_an_infeasible_trial(tmp_path, monkeypatch, capsys):
    """A two-trial study (fig4 only, 3 s) whose speed band no trial meets: exporting a trial warns (stderr,
    one line naming the violated constraint) and prints the verdict of the exported set."""
    monkeypatch.chdir(tmp_path)
    study = yaml.safe_load(data_file("studies", "quickstart.yaml").read_text())
    study.update(name="band", n_trials=2, scenarios=[{"initial": "fig4", "duration": 3}],
                 constraints={"target_speed": {"value": 2.0, "tol": 0.05}})
    (tmp_path / "band.yaml").write_text(yaml.safe_dump(study))
    log = str(tmp_path / "s.log")
    assert main(["tune", "band.yaml", "--storage", log, "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["export", "band", "--storage", log, "--trial", "0", "-o", "t0.yaml"]) == 0
    captured = capsys.readouterr()
    assert re.fullmatch(r"walktune: warning: trial #0 is infeasible: it violates target_speed \(by 1\.\d+\)\n",
                        captured.err)
    verdict = captured.out.splitlines()[-1]
    assert verdict == format_verdict(export_verdict(Gains.from_yaml(tmp_path / "t0.yaml"), actuation="joints"))
    assert verdict.startswith("verdict: ")
