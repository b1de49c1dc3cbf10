"""walktune.tuning.compare: the paper's push scenarios, the side-by-side table."""
from __future__ import annotations

import pytest

from walktune.config import repo_configs_dir
from walktune.controller.gains import Gains
from walktune.errors import ConfigError
from walktune.sim.result import Push
from walktune.tuning.compare import comparison_scenarios, format_comparison, run_comparison
from walktune.testing.fake import fake_rollout

TABLE2 = Gains.from_yaml(repo_configs_dir() / "gains" / "table2.yaml")


def test_paper_push_scenarios():
    scs = comparison_scenarios(("fig4", "fig5", "fig6"), pushes=True, duration=10.0)
    assert [s.name for s in scs] == ["fig4", "fig4+200N@4s", "fig4-200N@4s", "fig5", "fig5+200N@5.1s",
                                     "fig5-200N@5.1s", "fig6", "fig6+200N@5.8s", "fig6-200N@5.8s"]
    assert scs[2].pushes == (Push(4.0, 0.2, -200.0),)
    assert [s.name for s in comparison_scenarios(("fig5",), duration=3.0)] == ["fig5"]
    with pytest.raises(ConfigError, match="--duration 5: too short for the push at 5.1 s from fig5"):
        comparison_scenarios(("fig5",), pushes=True, duration=5.0)


def test_side_by_side_counts_falls_and_pushes():
    weak = TABLE2.with_values({"k_d2@1": 520.0})   # the fake walks it but it falls after a push
    fallen = TABLE2.with_values({"k_d2@1": 450.0, "th_b": 95.0})  # falls everywhere
    scs = comparison_scenarios(("fig4", "fig6"), pushes=True, duration=8.0)
    runs = run_comparison([("table2", TABLE2), ("weak", weak), ("fallen", fallen)], scs, rollout=fake_rollout)
    sums = [r.summary(scs) for r in runs]
    assert [(s["walked"], s["falls"], s["pushes_survived"], s["pushes"]) for s in sums] == [
        (6, 0, 4, 4), (2, 4, 0, 4), (0, 6, 0, 4)]
    assert sums[2]["stride_spread_walked"] is None and sums[0]["stride_spread_walked"] > 0
    assert set(runs[0].traces) == {s.name for s in scs}
    table = format_comparison(runs, scs)
    lines = table.splitlines()
    assert lines[0].split() == ["scenario", "metric", "table2", "weak", "fallen"]
    assert "fell@" in table
    walked = next(line for line in lines if "walked" in line and "summary" in line)
    assert walked.split()[-3:] == ["6/6", "2/6", "0/6"]
    pushes = next(line for line in lines if "pushes survived" in line)
    assert pushes.split()[-3:] == ["4/4", "0/4", "0/4"]
    speed = next(line for line in lines if "mean speed" in line)
    assert speed.split()[-1] == "-"  # nothing walked: no speed, not 0.000


def test_target_speed_adds_the_speed_error_row():
    fallen = TABLE2.with_values({"k_d2@1": 450.0, "th_b": 95.0})  # falls everywhere
    scs = comparison_scenarios(("fig4", "fig6"), duration=8.0)
    runs = run_comparison([("table2", TABLE2), ("fallen", fallen)], scs, rollout=fake_rollout, target_speed=0.8)
    lines = format_comparison(runs, scs).splitlines()
    row = next(line for line in lines if line.strip().startswith("speed error from 0.8 (m/s)"))
    walked = runs[0].evaluation.scenarios
    expected = sum(abs(r["speed"] - 0.8) for r in walked) / len(walked)
    assert row.split()[-2:] == [f"{expected:.3f}", "0.800"]  # a fall counts as the whole target
    plain = format_comparison(run_comparison([("table2", TABLE2)], scs, rollout=fake_rollout), scs)
    assert "speed error" not in plain


def test_compare_command_prints_the_speed_error_row():
    import subprocess
    import sys

    table3 = repo_configs_dir() / "gains" / "table3.yaml"
    table2 = repo_configs_dir() / "gains" / "table2.yaml"
    done = subprocess.run([sys.executable, "-m", "walktune.testing.cli", "compare", str(table2), str(table3),
                           "--scenarios", "fig4", "--duration", "3", "--target-speed", "0.8"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    speeds = next(line for line in done.stdout.splitlines() if "mean speed (walked)" in line).split()[-2:]
    errors = next(line for line in done.stdout.splitlines() if "speed error from 0.8 (m/s)" in line).split()[-2:]
    assert errors == [f"{abs(float(v) - 0.8):.3f}" for v in speeds]
