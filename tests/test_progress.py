"""Progress output: a live tqdm bar on a terminal, plain lines without a
carriage return when piped (walktune.progress), in the commands too."""
from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

from walktune.progress import progress_bar

REPO = Path(__file__).resolve().parents[1]


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def _run(stream, n=5, **kwargs):
    bar = progress_bar(total=n, desc="speed range", unit="run", stream=stream, **kwargs)
    for _ in range(n):
        bar.update()
    bar.close()
    return stream.getvalue()


def test_piped_progress_is_lines_without_carriage_returns():
    text = _run(io.StringIO(), n=5, interval=0.0)
    assert "\r" not in text and text.endswith("\n")
    lines = text.splitlines()
    assert lines[0].startswith("speed range: 0/5 runs") and lines[-1].startswith("speed range: 5/5 runs")
    assert [int(line.split(": ")[1].split("/")[0]) for line in lines] == [0, 1, 2, 3, 4, 5]  # one per run


def test_piped_progress_is_throttled_but_keeps_the_start_and_the_end():
    lines = _run(io.StringIO(), n=50, interval=3600.0).splitlines()
    assert [line.split(" [")[0] for line in lines] == ["speed range: 0/50 runs", "speed range: 50/50 runs"]


def test_terminal_gets_a_live_bar_and_disabled_gets_nothing():
    live = _run(_Tty(), n=5, leave=True)
    assert "\r" in live and "5/5" in live
    assert _run(io.StringIO(), n=5, enabled=False) == ""


def test_postfix_appears_in_the_piped_line():
    stream = io.StringIO()
    bar = progress_bar(total=2, desc="quickstart", unit="trial", stream=stream, interval=0.0)
    bar.set_postfix_str("best cot=0.19 (#1)", refresh=False)
    bar.update(2)
    bar.close()
    assert stream.getvalue().splitlines()[-1].startswith("quickstart: 2/2 trials [")
    assert stream.getvalue().splitlines()[-1].endswith(", best cot=0.19 (#1)]")


def _walktune(*argv, fake=False):
    """`walktune ARGV...` as a process (`walktune.testing.cli`: on the fake rollout, when `fake`)."""
    env = {**os.environ, "PYTHONPATH": str(REPO / "src")}
    code = f"import sys; from walktune.{'testing.cli' if fake else 'cli'} import main; sys.exit(main())"
    return subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=300, env=env,
                          cwd=REPO)


def test_sweep_piped_writes_progress_lines():
    proc = _walktune("sweep", "--grid", "k_d2@1=700,800", "--sim-duration", "0.5", "--actuation", "ideal",
                     "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    assert "\r" not in proc.stderr and "\r" not in proc.stdout
    assert "speed range: 0/2 runs" in proc.stderr and "speed range: 2/2 runs" in proc.stderr


def test_tune_piped_writes_progress_lines(tmp_path):
    """tune's bar (tuning/study.py) follows the same rule: lines, not hidden."""
    storage = tmp_path / "studies.log"
    proc = _walktune("tune", str(REPO / "studies" / "quickstart.yaml"), "--n-trials", "3", "--storage", str(storage),
                     fake=True)
    assert proc.returncode == 0, proc.stderr
    assert "\r" not in proc.stderr
    assert "quickstart: 0/3 trials" in proc.stderr and "quickstart: 3/3 trials" in proc.stderr
