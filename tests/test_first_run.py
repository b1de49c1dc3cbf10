"""The first run on a machine: the kernels compile once, and the user is told
so at once; a missing or failing C compiler is one clear line."""
import os
import selectors
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: `walktune simulate ...` (the installed entry point; its code from this checkout through PYTHONPATH)
_ENTRY = [shutil.which("walktune")] if shutil.which("walktune") else [
    sys.executable, "-c", "import sys; from walktune.cli import main; sys.exit(main())"]
CMD = _ENTRY + ["simulate", "--gains", str(ROOT / "configs/gains/table2.yaml"),
       "--initial", "fig4", "--duration", "1"]


def _env(cache: Path, **extra) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    env["WALKTUNE_CACHE"] = str(cache)
    env["WALKTUNE_SPECIALIZE"] = "0"  # no background compiler (tests/test_sim_adaptive.py has it)
    env.update(extra)
    return env


@pytest.mark.slow  # about 18 s in the full run
def test_first_run_says_it_compiles_within_5_s(tmp_path):
    t0 = time.perf_counter()
    proc = subprocess.Popen(CMD, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path,
                            env=_env(tmp_path / "cache"))
    try:
        sel = selectors.DefaultSelector()
        sel.register(proc.stderr, selectors.EVENT_READ)
        assert sel.select(timeout=5.0), "no line on stderr within 5 s of starting"
        first = proc.stderr.readline()
        elapsed = time.perf_counter() - t0
        assert elapsed < 5.0, f"first stderr line after {elapsed:.1f} s"
        assert first.startswith("compiling walktune's kernels once for this machine"), first
        assert str(tmp_path / "cache") in first and " s;" in first
        out, rest = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, rest
    assert "compiled in" in rest.splitlines()[-1] or any("kernels compiled in" in ln for ln in rest.splitlines())
    assert "status" in out
    assert list((tmp_path / "cache").glob("kernels_*.so"))
    # a second run finds the cache: no compilation notice
    again = subprocess.run(CMD, capture_output=True, text=True, cwd=tmp_path, env=_env(tmp_path / "cache"),
                           timeout=600, check=False)
    assert again.returncode == 0 and "compiling" not in again.stderr


def test_no_c_compiler_is_one_line_exit_2(tmp_path):
    r = subprocess.run(CMD, capture_output=True, text=True, cwd=tmp_path, timeout=300, check=False,
                       env=_env(tmp_path / "cache", CC="/nonexistent/cc"))
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("walktune: error:")]
    assert len(lines) == 1 and "apt-get install gcc" in lines[0] and "CC=" in lines[0]
    assert "Traceback" not in r.stderr
    assert not list((tmp_path / "cache").glob("*.so"))


@pytest.mark.slow  # about 1.9 s in the fast tier's measured run
def test_failing_compiler_reports_its_stderr_in_one_line(tmp_path):
    cc = tmp_path / "badcc"
    cc.write_text("#!/bin/sh\necho 'badcc: fatal error: out of cheese' >&2\nexit 4\n")
    cc.chmod(0o755)
    r = subprocess.run(CMD, capture_output=True, text=True, cwd=tmp_path, timeout=300, check=False,
                       env=_env(tmp_path / "cache", CC=str(cc)))
    assert r.returncode == 1, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("walktune: error:")]
    assert len(lines) == 1 and "out of cheese" in lines[0] and "exit status 4" in lines[0]
    assert "Traceback" not in r.stderr
    assert not list((tmp_path / "cache").glob("*.so"))


def test_compiler_error_keeps_the_full_stderr():
    from walktune.errors import CompilerError, ConfigError, NoCompilerError

    e = CompilerError("failed", stderr="line 1\nline 2")
    assert e.stderr == "line 1\nline 2" and str(e) == "failed"
    assert issubclass(NoCompilerError, ConfigError)  # the CLI's exit status 2


@pytest.mark.slow  # about 10 s in the full run
def test_processes_starting_at_once_compile_once(tmp_path):
    """Two processes with the same empty cache: one compiles, the other waits
    for its library (a file lock) and loads it."""
    code = ("import walktune as wt; b = wt.Biped.default(); "
            "r = wt.simulate(b, wt.Gains.from_yaml(sys.argv[1]), wt.initial_state('fig4', b), duration=0.2, "
            "actuation='ideal'); print(r.status)")
    cmd = [sys.executable, "-c", "import sys; " + code, str(ROOT / "configs/gains/table2.yaml")]
    env = _env(tmp_path / "cache", WALKTUNE_SPECIALIZE="1")
    procs = [subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
             for _ in range(2)]
    outs = [p.communicate(timeout=600) for p in procs]
    assert all(p.returncode == 0 for p in procs), [e for _, e in outs]
    notices = sum("compiling walktune's kernels once" in err for _, err in outs)
    assert notices == 1, [err for _, err in outs]
    assert all(out.strip() for out, _ in outs)
    # one library at -O0, and (once the one background compiler is done) one optimized
    deadline = time.time() + 600
    while list((tmp_path / "cache").glob("kernels_*.building")) and time.time() < deadline:
        time.sleep(0.5)
    assert len(list((tmp_path / "cache").glob("kernels_ideal_*.so"))) == 2


@pytest.mark.slow  # about 66 s in the full run
def test_slow_libraries_start_at_O0_and_the_optimized_ones_follow(tmp_path):
    """On a new machine `joints` runs at once on -O0 libraries; the optimized
    ones compile in the background, and a later process loads them and gets
    the same walk (to round-off)."""
    code = ("import sys, walktune as wt; from walktune.sim import kernels as K; b = wt.Biped.default(); "
            "r = wt.simulate(b, wt.Gains.from_yaml(sys.argv[1]), wt.initial_state('fig4', b), duration=3.0, "
            "actuation='joints'); ks = K.Kernels.for_biped(b); "
            "print(r.status, repr(float(r.q[-1, 0])), sorted(ks.pending))")
    cmd = [sys.executable, "-c", code, str(ROOT / "configs/gains/table2_fast.yaml")]
    env = _env(tmp_path / "cache", WALKTUNE_SPECIALIZE="1")
    first = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, check=False)
    assert first.returncode == 0, first.stderr
    assert "compiling in the background" in first.stderr
    status, x_end, pending = first.stdout.split(" ", 2)
    assert "joints" in pending
    _wait_idle(tmp_path / "cache")
    later = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=600, check=False)
    assert later.returncode == 0 and "compiling walktune's kernels" not in later.stderr, later.stderr
    status2, x_end2, pending2 = later.stdout.split(" ", 2)
    assert pending2.strip() == "[]"                     # the optimized libraries
    assert status2 == status and abs(float(x_end2) - float(x_end)) < 1e-6
    _wait_idle(tmp_path / "cache")
    assert not list((tmp_path / "cache").glob("build-*"))  # the background compilers cleaned up


@pytest.mark.slow  # about 6 s in the full run
def test_specialize_0_runs_nothing_in_the_background(tmp_path):
    """WALKTUNE_SPECIALIZE=0 (as the message of the background compiler says)
    turns it off: the optimized libraries are compiled at once, no job is
    queued and no process is left behind."""
    r = subprocess.run(CMD + ["--actuation", "ideal"], capture_output=True, text=True, cwd=tmp_path, timeout=600,
                       check=False, env=_env(tmp_path / "cache"))
    assert r.returncode == 0, r.stderr
    assert "in the background" not in r.stderr
    cache = tmp_path / "cache"
    assert len(list(cache.glob("kernels_ideal_*.so"))) == 1
    assert not list(cache.glob("*.building")) and not list(cache.glob("special*.job"))


@pytest.mark.slow  # about 15 s in the full run
def test_the_background_compiler_says_where_it_runs_and_how_to_turn_it_off(tmp_path):
    r = subprocess.run(CMD + ["--actuation", "ideal"], capture_output=True, text=True, cwd=tmp_path, timeout=600,
                       check=False, env=_env(tmp_path / "cache", WALKTUNE_SPECIALIZE="1"))
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if "in the background" in ln]
    assert len(lines) == 1, r.stderr  # one line, however many compilers start
    assert str(tmp_path / "cache") in lines[0] and "WALKTUNE_SPECIALIZE=0" in lines[0]
    assert "walktune cache info" in lines[0]
    _wait_idle(tmp_path / "cache")


def _wait_idle(cache: Path, timeout: float = 600) -> None:
    """Until the cache's background compilers are done (a test leaves none behind)."""
    import fcntl

    deadline = time.time() + timeout
    while time.time() < deadline:
        busy = bool(list(cache.glob("*.building")) or list(cache.glob("special-*.job")))
        if not busy and (cache / "special.lock").exists():
            with open(cache / "special.lock", "w") as fh:
                try:
                    fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
                except OSError:
                    busy = True
        if not busy:
            return
        time.sleep(0.5)
