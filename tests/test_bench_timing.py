"""The benchmarks' shared timing (bench/_timing.py, which bench/rollout.py's robot profiles and
bench/terrain.py's flat and rough runs use): interleaved rounds, each timed rollout after gc.collect(),
and the wait for the kernel cache's background compilers (a real detached process with a `.building`
marker, which it removes at its end, as `walktune.codegen.background.spawn` starts one) before the timed rollouts."""
from __future__ import annotations

import gc
import importlib.util
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

BENCH = Path(__file__).resolve().parents[1] / "bench" / "_timing.py"


@pytest.fixture(scope="module")
def bench() -> Any:
    spec = importlib.util.spec_from_file_location("bench_timing", BENCH)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(BENCH.parent))  # as `python bench/NAME.py`: the bench folder first
    try:
        spec.loader.exec_module(mod)
    finally:
        sys.path.remove(str(BENCH.parent))
    return mod


class _Cycle:
    """Garbage only the cyclic collector frees: it records when."""

    def __init__(self, log: list[str]):
        self.log, self.me = log, self

    def __del__(self) -> None:
        self.log.append("collected")


def test_rounds_interleave_and_collect_before_each_timed_run(bench: Any, tmp_path: Path,
                                                             monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WALKTUNE_CACHE", str(tmp_path))  # an empty cache: no compiler to wait for
    log: list[str] = []

    def make(label: str) -> Any:
        def run() -> str:
            log.append(label)
            _Cycle(log)  # garbage left behind for the next timed run's gc.collect()
            return label
        return run

    gc.disable()  # only the bench's own gc.collect() frees the cycles
    try:
        timed = bench.interleaved({"a": make("a"), "b": make("b")}, 3)
    finally:
        gc.enable()
    runs = [x for x in log if x != "collected"]
    # a warm-up of each, the second warm-up of each after the wait, then three rounds a, b
    assert runs == ["a", "b", "a", "b"] + ["a", "b"] * 3
    # each timed run (the last six) starts with the garbage of the run before it already collected
    timed_starts = [i for i, x in enumerate(log) if x != "collected"][4:]
    for i in timed_starts:
        assert log[i - 1] == "collected"
    assert set(timed) == {"a", "b"}
    for label, (wall, cpu_min, cpu_med, out) in timed.items():
        assert out == label
        assert 0.0 <= cpu_min <= cpu_med and wall >= 0.0


def test_settle_waits_for_a_running_background_compiler(bench: Any, tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WALKTUNE_CACHE", str(tmp_path))
    marker = tmp_path / "x.so.building"
    # as spawn's detached shell: it compiles (here: sleeps), then removes its marker
    proc = subprocess.Popen(["sh", "-c", f"sleep 1.5; rm -f '{marker}'"], start_new_session=True)
    try:
        marker.write_text(str(proc.pid))
        t0 = time.perf_counter()
        note = bench.settle(wait_s=30.0)
        waited = time.perf_counter() - t0
    finally:
        proc.kill()
        proc.wait()
    assert 1.0 <= waited < 30.0  # until the compiler ended (its pid gone), not the whole bound
    assert note.startswith("waited") and "still running" not in note


def test_settle_names_a_compiler_still_running_at_its_bound(bench: Any, tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WALKTUNE_CACHE", str(tmp_path))
    proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (tmp_path / "y.so.building").write_text(str(proc.pid))
        note = bench.settle(wait_s=0.3)
    finally:
        proc.kill()
        proc.wait()
    assert f"still running after 0 s: pids {proc.pid}" in note


def test_settle_without_a_compiler_returns_at_once(bench: Any, tmp_path: Path,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("WALKTUNE_CACHE", str(tmp_path))
    (tmp_path / "z.so.building").write_text("999999999")  # a marker whose process is gone
    t0 = time.perf_counter()
    note = bench.settle(wait_s=30.0)
    # no wait; what may follow a comma is Kernels.refresh_all's: libraries that the background compiler of an
    # earlier test of this session built meanwhile (not this test's cache)
    assert note.split(",")[0] == "no background compiler" and time.perf_counter() - t0 < 10.0, note
