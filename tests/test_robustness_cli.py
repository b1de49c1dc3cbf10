"""`walktune robustness`: episodes, workers, interrupts, output, bad input."""
from __future__ import annotations

import json
from dataclasses import dataclass
import os
import signal
import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from walktune.cli import main
from walktune.robustness.episodes import episode_seeds, make_episodes, run_episodes, step_times
from walktune.robustness.report import survival_curve
from walktune.testing.bernoulli import BernoulliWalker
from walktune.testing.processes import CLI, wait_for


def _json(capsys, argv, walker=None) -> dict:
    assert main(argv, walker=walker) == 0
    return json.loads(capsys.readouterr().out)


@pytest.fixture
def bernoulli():
    """The walker the episodes are walked with: a Bernoulli walker (fall chance 0.01 per step)."""
    return BernoulliWalker(0.01)


def test_the_seeds_of_an_episode_depend_on_the_seed_and_its_index_only():
    """Episode i's words are SeedSequence(SEED).spawn(n)[i]'s, whatever n and whoever asks first."""
    children = np.random.SeedSequence(7).spawn(5)
    assert [episode_seeds(7, i) for i in range(5)] == [tuple(int(w) for w in c.generate_state(4)) for c in children]
    assert len({episode_seeds(7, i) for i in range(50)}) == 50


def test_the_same_seed_gives_the_same_episodes_with_one_or_two_workers(capsys, bernoulli):
    argv = ["robustness", "--episodes", "40", "--max-steps", "300", "--seed", "5", "--json", "--no-progress"]
    one = _json(capsys, argv + ["--workers", "1"], walker=bernoulli)
    two = _json(capsys, argv + ["--workers", "2"], walker=bernoulli)
    for d in (one, two):
        d.pop("wall_time"), d.pop("workers")
    assert one == two
    assert one["complete"] and one["episodes_done"] == 40 and len(one["steps"]) == 40
    assert 0 < one["falls"] < 40  # p K = 3: a mixture of falls and censored episodes
    assert one["mfpt_lower95"] <= one["mfpt"]
    assert one["falls"] == sum(one["fell"]) and one["causes"] == {"fell: Bernoulli step": one["falls"]}
    assert one["randomised"] is False  # the Bernoulli walker's randomness is its own: the command sees flat ground
    other = _json(capsys, argv[:-3] + ["7", "--json", "--no-progress"], walker=bernoulli)
    assert other["steps"] != one["steps"]


def test_a_run_with_nothing_randomised_says_so(capsys, bernoulli):
    argv = ["robustness", "--episodes", "3", "--max-steps", "50", "--no-progress"]
    assert main(argv, walker=bernoulli) == 0
    cap = capsys.readouterr()
    assert "nothing is randomised" in cap.err and "every episode is the same walk" in cap.out
    assert main([*argv, "--model-error", "0.1"], walker=bernoulli) == 0
    cap = capsys.readouterr()
    assert "nothing is randomised" not in cap.err + cap.out


def test_out_writes_the_report_and_the_survival_plot(tmp_path, capsys, bernoulli):
    out = tmp_path / "rb"
    d = _json(capsys, ["robustness", "--episodes", "10", "--max-steps", "200", "--json", "--no-progress",
                       "--out", str(out)], walker=bernoulli)
    assert json.loads((out / "robustness.json").read_text()) == d
    assert (out / "survival.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_survival_curve_is_the_fraction_still_walking():
    steps, fell = [3, 5, 5, 0, 5], [True, False, True, True, False]
    s, alive = survival_curve(steps, fell)
    brute = [sum(1 for n, f in zip(steps, fell) if not (f and n < k)) / len(steps) for k in s]
    assert list(alive) == brute and alive[0] == 1.0 and alive[-1] == 0.6  # 2 of 5 fell before step 5


@pytest.mark.parametrize("args, needle", [
    (["--episodes", "0"], "--episodes"),
    (["--max-steps", "-3"], "--max-steps"),
    (["--seed", "-1"], "--seed"),
    (["--workers", "0"], "--workers"),
    (["--gains", "nope"], "nope"),
    (["--initial", "fig9"], "fig9"),
    (["--model-error", "2"], "--model-error"),
    (["--max-steps", "100000000"], "--max-steps"),
    (["--terrain", "bumpy"], "bumpy"),
])
def test_bad_input_is_one_line_and_exit_2(tmp_path, capsys, args, needle):
    assert main(["robustness", *args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_a_chain_of_rollouts_walks_as_one_long_rollout():
    """An episode's chunks start where the previous one ended (state and held contacts): two 20 s
    rollouts strike at the times of one 40 s rollout."""
    import walktune
    from walktune.config import resolve_gains_path

    biped = walktune.Biped.default()
    gains = walktune.Gains.from_yaml(resolve_gains_path("v0.81"))
    q = walktune.initial_state("fig4", biped)
    one = walktune.simulate(biped, gains, q, duration=40.0)
    a = walktune.simulate(biped, gains, q, duration=20.0)
    held = tuple(n for i, n in enumerate(("toe_r", "heel_r", "toe_l", "heel_l")) if int(a.active[-1]) >> i & 1)
    b = walktune.simulate(biped, gains, a.q[-1], qdot0=a.qdot[-1], duration=20.0, touching=held)
    s1 = [e.t for e in one.events if e.kind == "strike"]
    s2 = [e.t for e in a.events if e.kind == "strike"] + [20.0 + e.t for e in b.events if e.kind == "strike"]
    assert len(s1) == len(s2) > 40
    assert np.abs(np.subtract(s1, s2)).max() < 1e-5
    # and `walk` from rest counts the steps of the long rollout: K = 30 reached at its 30th step
    steps, _ = step_times(biped, one.events, None)
    [ep] = make_episodes(gains=gains, initial="fig4", episodes=1, max_steps=30, seed=0, start="rest")
    [r] = list(run_episodes([ep]))
    assert (r.steps, r.fell, r.cause) == (30, False, "")
    assert r.t_end == pytest.approx(steps[29], abs=1e-5)


def test_a_step_is_a_landing_of_the_other_foot_ahead_of_the_standing_one():
    """fig4 has the right heel ahead: a right strike is a step, a second right strike (a bounce) is
    not, a left strike behind the right heel is not."""
    import walktune
    from walktune.sim.result import Event

    biped = walktune.Biped.default()
    q = walktune.initial_state("fig4", biped)
    pts = biped.points(q)
    assert pts["heel_r"][0] > pts["heel_l"][0]
    ev = [Event(0.1, "strike", "heel_r", q, np.zeros(9)), Event(0.2, "strike", "heel_r", q, np.zeros(9)),
          Event(0.3, "touchdown", "toe_r", q, np.zeros(9)), Event(0.4, "strike", "toe_l", q, np.zeros(9))]
    assert step_times(biped, ev, None) == ([0.1], "r")
    assert step_times(biped, ev, "r") == ([], "r")
    mirrored = q.copy()
    mirrored[[3, 4, 5, 6, 7, 8]] = q[[6, 7, 8, 3, 4, 5]]  # swap the legs: the left heel ahead
    assert step_times(biped, [Event(0.5, "strike", "heel_l", mirrored, np.zeros(9))], "r") == ([0.5], "l")


def _start(args, **kw):
    return subprocess.Popen([sys.executable, "-c", CLI, *map(str, args)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **kw)


def _progress_lines(proc) -> list[str]:
    """stderr's lines, read as they come by a thread (the progress lines: `walktune.progress`)."""
    lines: list[str] = []

    def read():
        for line in proc.stderr:
            lines.append(line)

    threading.Thread(target=read, daemon=True).start()
    return lines


def _episodes_done(lines: list[str]) -> int:
    found = [re.search(r"robustness: (\d+)/", line) for line in lines]
    return max((int(m.group(1)) for m in found if m), default=-1)


@pytest.mark.slow  # 7-12 s: the first progress line with a finished episode comes after LOG_INTERVAL (5 s)
def test_sigint_prints_what_was_measured_marked_incomplete_and_exits_130():
    """A real SIGINT to a real process with two pool workers, mid-run (Bernoulli episodes of 0.25 s each),
    once its progress says that some episodes finished."""
    proc = _start(["--fake-walker", "0.002:0.25", "robustness", "--episodes", "200", "--max-steps", "500",
                   "--workers", "2", "--json"], start_new_session=True)
    lines = _progress_lines(proc)
    wait_for(lambda: _episodes_done(lines) >= 1 or proc.poll() is not None, timeout=60, what="a finished episode")
    assert proc.poll() is None, lines
    t0 = time.monotonic()
    os.kill(proc.pid, signal.SIGINT)
    out = proc.stdout.read()
    proc.wait(timeout=30)
    err = "".join(lines)
    assert proc.returncode == 130, err
    assert time.monotonic() - t0 < 2.0
    assert "Traceback" not in err and "interrupted" in err
    d = json.loads(out)
    assert d["complete"] is False and 0 < d["episodes_done"] < 200
    assert len(d["steps"]) == d["episodes_done"] == len(d["episode_index"])
    assert d["mfpt_lower95"] is not None


@pytest.mark.slow  # about 15 s: the real simulator in two workers
def test_sigint_stops_the_real_simulator_with_its_partial_report():
    proc = _start(["robustness", "--gains", "v0.81", "--episodes", "50", "--max-steps", "300", "--workers", "2"],
                  start_new_session=True)
    lines = _progress_lines(proc)
    wait_for(lambda: _episodes_done(lines) >= 1 or proc.poll() is not None, timeout=120, what="a finished episode")
    assert proc.poll() is None, lines
    os.kill(proc.pid, signal.SIGINT)
    out = proc.stdout.read()
    proc.wait(timeout=30)
    err = "".join(lines)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "INCOMPLETE" in out and "MFPT" in out


@pytest.mark.slow  # about 30 s: the real simulator on rough ground, in-process and in two workers
def test_real_episodes_repeat_bit_for_bit_with_one_or_two_workers(capsys):
    argv = ["robustness", "--gains", "v0.81", "--terrain", "rough:sigma=0.02,corr=0.2", "--episodes", "3",
            "--max-steps", "40", "--model-error", "0.1", "--json", "--no-progress"]
    one = _json(capsys, argv + ["--workers", "1"])
    two = _json(capsys, argv + ["--workers", "2"])
    for d in (one, two):
        d.pop("wall_time"), d.pop("workers")
    assert one == two and one["episodes_done"] == 3
    assert one["randomised"] is True and one["terrain"] == "rough:sigma=0.02,corr=0.2"


def test_every_episode_walks_on_its_own_terrain_draw():
    from walktune.robustness.episodes import _with_seed

    eps = make_episodes(gains=None, initial="fig4", episodes=3, max_steps=10, seed=0,
                        terrain="rough:sigma=0.01,corr=0.2")
    specs = [_with_seed(e.terrain, e.terrain_seed) for e in eps]
    assert len(set(specs)) == 3 and all(s.startswith("rough:sigma=0.01,corr=0.2,seed=") for s in specs)
    assert _with_seed("rough:sigma=0.01,corr=0.2,seed=5", 7) == "rough:sigma=0.01,corr=0.2,seed=7"
    assert _with_seed("flat", 7) == "flat"


@dataclass(frozen=True)
class _Raising:
    """A walker whose episode 1 raises (not physics)."""

    def __call__(self, episode):
        if episode.index == 1:
            raise RuntimeError("kernel exploded")
        return BernoulliWalker(0.01)(episode)


def test_an_episode_that_raised_is_an_error_never_a_fall(capsys):
    assert main(["robustness", "--episodes", "4", "--max-steps", "100", "--json", "--no-progress"],
                walker=_Raising()) == 1
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["errors"] == {"1": "error: RuntimeError: kernel exploded"}
    assert d["episode_index"] == [0, 2, 3] and "kernel exploded" in cap.err
    assert all("error" not in c for c in d["causes"])


@pytest.mark.parametrize("spec, says", [
    ("rough:sigma=-1,corr=0.2", "sigma = -1.0: expected a number >= 0 (m)"),
    ("rough:sigma=0.01,corr=0.2,seed=1", "seed=1: leave the seed out: each episode draws its own terrain, seeded"
                                         " from the run's seed"),
    ("rough:sigma=-1,corr=0.2, seed=x", "seed=x: leave the seed out"),
])
def test_a_bad_rough_spec_is_named_as_given(tmp_path, capsys, spec, says):
    """The command seeds each episode's draw itself: the one-line refusal names the user's spec once and what
    is wrong (a seed= of its own among it, which the episodes would not use), never the draw's spec with a
    seed the user did not write."""
    assert main(["robustness", "--terrain", spec, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"walktune: error: --terrain {spec!r}: {says}") and "\n" not in err, err
    assert "seed=0" not in err and not (tmp_path / "o").exists()
