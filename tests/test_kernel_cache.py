"""The kernel cache as a security boundary: a private folder, plain-data job
files, sealed libraries (walktune.codegen.cache); its bound and `walktune cache`."""
import json
import os
import pickle
import pwd
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_ENTRY = [sys.executable, "-c", "import sys; from walktune.cli import main; sys.exit(main())"]
SIM = _ENTRY + ["simulate", "--gains", str(ROOT / "configs/gains/table2.yaml"), "--initial", "fig4",
                "--duration", "0.5", "--actuation", "ideal"]


def _env(cache: Path, **extra) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    env["WALKTUNE_CACHE"] = str(cache)
    env["WALKTUNE_SPECIALIZE"] = "0"
    env.pop("WALKTUNE_CACHE_MAX_MB", None)  # the default bound, unless a test sets one (not the caller's)
    env.update(extra)
    return env


def _run(cmd, cache: Path, **extra) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, capture_output=True, text=True, env=_env(cache, **extra), timeout=900, check=False)


def _one_error(r: subprocess.CompletedProcess) -> str:
    assert "Traceback" not in r.stderr, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("walktune: error:")]
    assert len(lines) == 1, r.stderr
    return lines[0]


# a private folder ----------------------------------------------------------
@pytest.mark.slow  # about 6 s in the full run
def test_a_new_cache_is_made_0700_whatever_the_umask(tmp_path):
    cache = tmp_path / "deep" / "cache"
    r = subprocess.run(SIM, capture_output=True, text=True, env=_env(cache), timeout=900, check=False,
                       preexec_fn=lambda: os.umask(0o002))
    assert r.returncode == 0, r.stderr
    assert oct(cache.stat().st_mode & 0o777) == oct(0o700)


@pytest.mark.parametrize("mode", [0o777, 0o770, 0o1777])
@pytest.mark.slow  # about 2.5 s in the fast tier's measured run (all its cases)
def test_a_cache_that_others_may_write_is_refused(tmp_path, mode):
    cache = tmp_path / "cache"
    cache.mkdir()
    os.chmod(cache, mode)
    r = _run(SIM, cache)
    assert r.returncode == 2, r.stderr
    line = _one_error(r)
    assert str(cache) in line and "writable by" in line and f"chmod 700 {cache}" in line and "WALKTUNE_CACHE" in line
    assert not list(cache.iterdir())  # nothing compiled, nothing loaded


_OTHER = "wt-cache-other"


@pytest.fixture
def other_user():
    """A real second user (made with useradd, removed afterwards)."""
    if os.geteuid() != 0:
        pytest.skip("needs root to create a second user (useradd) and give it a folder")
    if shutil.which("useradd") is None:
        pytest.skip("useradd is not installed")
    made = False
    try:
        pwd.getpwnam(_OTHER)
    except KeyError:
        subprocess.run(["useradd", "--no-create-home", "--shell", "/usr/sbin/nologin", _OTHER], check=True)
        made = True
    try:
        yield pwd.getpwnam(_OTHER)
    finally:
        if made:
            subprocess.run(["userdel", _OTHER], check=False)


def test_a_cache_owned_by_another_user_is_refused(tmp_path, other_user):
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    os.chown(cache, other_user.pw_uid, other_user.pw_gid)
    r = _run(SIM, cache)
    assert r.returncode == 2, r.stderr
    line = _one_error(r)
    assert str(cache) in line and f"owned by uid {other_user.pw_uid}" in line and "not by you" in line
    assert not list(cache.iterdir())


def test_the_background_compiler_refuses_an_unsafe_cache(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir()
    os.chmod(cache, 0o777)
    (cache / "special-x.job").write_text("{}")
    r = _run([sys.executable, "-m", "walktune.codegen.specialize", str(cache)], cache)
    assert r.returncode == 2 and "writable by group and others" in r.stderr
    assert (cache / "special-x.job").exists()  # nothing in an unsafe folder is read


# plain-data job files ------------------------------------------------------
class _Payload:
    """A pickle that, when loaded, creates a file (what a planted job would do)."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _private(tmp_path: Path) -> Path:
    cache = tmp_path / "cache"
    cache.mkdir(mode=0o700)
    return cache


def test_a_planted_pickle_job_is_not_run_and_is_removed(tmp_path):
    cache = _private(tmp_path)
    marker = tmp_path / "pwned"
    with open(cache / "special-evil.job", "wb") as fh:
        pickle.dump({"params": _Payload(marker), "items": []}, fh)
    (cache / "special-list.job").write_text("[1, 2, 3]")       # not a mapping
    (cache / "special-garbage.job").write_bytes(os.urandom(200))
    (cache / "special-path.job").write_text(json.dumps(          # no path is ever taken from a job
        {"params": {}, "items": [["ideal", [0] * 20, "/tmp/x.so"]]}))
    r = _run([sys.executable, "-m", "walktune.codegen.specialize", str(cache)], cache)
    assert r.returncode == 0, r.stderr
    assert not marker.exists()
    assert not list(cache.glob("special-*.job"))
    reported = [ln for ln in r.stderr.splitlines() if "removed the bad job file" in ln]
    assert len(reported) == 4 and all("(not run)" in ln for ln in reported), r.stderr
    assert "not JSON" in r.stderr and "expected a mapping" in r.stderr


@pytest.mark.slow  # about 1.7 s in the fast tier's measured run
def test_a_bad_job_does_not_block_the_good_ones(tmp_path):
    """The good job after a bad one is built (before, a bad one raised and stayed, and nothing was built again)."""
    import walktune as wt
    from walktune.codegen.names import special_name
    from walktune.codegen.job_data import params_to_data

    cache = _private(tmp_path)
    (cache / "special-0bad.job").write_text("[]")
    os.utime(cache / "special-0bad.job", (time.time() - 10, time.time() - 10))  # the older one: read first
    flags = [1, 1, 0, 0, 0, 0] + [0] * 6 + [1, 1, 0, 0, 0, 0] + [1, 0]
    (cache / "special-1good.job").write_text(json.dumps(
        {"params": params_to_data(wt.Biped.default().params), "items": [["ideal", flags]]}))
    r = _run([sys.executable, "-m", "walktune.codegen.specialize", str(cache)], cache)
    assert r.returncode == 0, r.stderr
    name = special_name("ideal", flags)
    built = list(cache.glob(f"special_{name}_*.so"))
    assert len(built) == 1 and (cache / (built[0].name + ".json")).exists()
    assert not list(cache.glob("special-*.job"))


def test_job_files_are_json_of_plain_data():
    import walktune as wt
    from walktune.codegen.job_data import BadJob, params_from_data, params_to_data

    params = wt.Biped.default().params
    data = json.loads(json.dumps(params_to_data(params)))
    assert repr(params_from_data(data)) == repr(params)  # the same library names
    for bad in ([], {"L": 1}, dict(data, L="1.8"), dict(data, L=float("nan")), dict(data, torso=[1, 2])):
        with pytest.raises(BadJob):
            params_from_data(bad)


# sealed libraries ----------------------------------------------------------
@pytest.mark.parametrize("damage", ["empty", "truncated", "flipped", "no sidecar"])
@pytest.mark.slow  # about 47 s in the full run
def test_a_damaged_library_is_built_again_and_the_rollout_works(tmp_path, damage):
    cache = _private(tmp_path)
    first = _run(SIM + ["--json"], cache)
    assert first.returncode == 0, first.stderr
    (lib,) = cache.glob("kernels_ideal_*.so")
    data = lib.read_bytes()
    if damage == "empty":
        lib.write_bytes(b"")
    elif damage == "truncated":
        lib.write_bytes(data[: len(data) // 2])
    elif damage == "flipped":  # same size, other bytes
        lib.write_bytes(data[:1000] + bytes([data[1000] ^ 0xFF]) + data[1001:])
    else:
        (cache / (lib.name + ".json")).unlink()
    again = _run(SIM + ["--json"], cache)
    assert again.returncode == 0, again.stderr
    assert "Cannot load shared library" not in again.stderr and "Traceback" not in again.stderr
    assert f"kernel library {lib} is damaged or unsealed" in again.stderr and "built again" in again.stderr
    assert json.loads(again.stdout)["status"] == json.loads(first.stdout)["status"]
    assert lib.read_bytes() == data  # rebuilt: the same library
    seal = json.loads((cache / (lib.name + ".json")).read_text())
    assert seal["size"] == len(data)


@pytest.mark.slow  # about 1.5 s in the fast tier's measured run
def test_a_damaged_specialized_library_is_not_loaded(tmp_path, monkeypatch):
    """In process: a truncated specialized library is discarded and requested again, the generic one serves."""
    import numpy as np

    import walktune as wt
    from walktune.codegen import cache as C
    from walktune.codegen.build import compile_special
    from walktune.codegen.names import library_path, special_name
    from walktune.sim import kernels as K

    cache = _private(tmp_path)
    monkeypatch.setenv("WALKTUNE_CACHE", str(cache))
    biped = wt.Biped.default()
    flags = np.array([1, 1, 0, 0, 0, 0] + [0] * 6 + [1, 1, 0, 0, 0, 0] + [1, 0], float)
    so = library_path(biped, "ideal", name=special_name("ideal", flags))
    compile_special(biped, "ideal", flags, so)
    assert C.valid(so)
    so.write_bytes(so.read_bytes()[:4096])
    ks = K.Kernels(biped)
    assert ks.special_driver("ideal", flags) is None   # not loaded: no "Cannot load shared library"
    assert not so.exists() and list(ks._requests)       # removed, and asked for again


# the bound and `walktune cache info|clear` -----------------------------------
CACHE = _ENTRY + ["cache"]


def _fake_lib(tmp: Path, name: str, size: int) -> Path:
    p = tmp / name
    p.write_bytes(os.urandom(size))
    return p


def test_the_least_recently_used_libraries_go_beyond_the_cap(tmp_path, monkeypatch):
    from walktune.codegen import cache as C

    cache = _private(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.setenv("WALKTUNE_CACHE_MAX_MB", "1")
    libs = []
    for i in range(3):
        lib = cache / f"special_ideal_a{i}s0m0f0_0123456789abcdef.so"
        (cache / f"special_ideal_a{i}s0m0f0_0123456789abcdef.so.queued").write_text("1")
        C.seal(_fake_lib(work, f"t{i}", 400_000), lib)
        os.utime(cache / (lib.name + ".json"), (time.time() - 100 + i, time.time() - 100 + i))
        libs.append(lib)
    # 1.2 MB > 1 MB: the least recently used (the first) went when the third came
    assert [p.exists() for p in libs] == [False, True, True]
    assert not (cache / (libs[0].name + ".json")).exists() and not Path(str(libs[0]) + ".queued").exists()
    assert C.valid(libs[1])  # a load (checked before it) marks it used now
    fourth = cache / "kernels_ideal_fedcba9876543210.so"
    C.seal(_fake_lib(work, "t3", 400_000), fourth)
    assert [p.exists() for p in libs[1:]] == [True, False] and fourth.exists()
    assert sum(size for _, size, _ in C.entries(cache)) <= 1_000_000
    big = cache / "optimize_qp_0000000000000000.so"  # one larger than the cap is kept: it was just built
    C.seal(_fake_lib(work, "t4", 1_200_000), big)
    assert big.exists() and C.valid(big) and [lib for lib, _, _ in C.entries(cache)] == [big]


def test_stale_then_specialised_libraries_go_before_the_generic_ones(tmp_path, monkeypatch):
    """The eviction order on a real cache folder: a library unused for STALE_DAYS goes first, then the
    mode-specialised ones (least recently used first), and a generic library older than them stays."""
    from walktune.codegen import cache as C

    cache = _private(tmp_path)
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.setenv("WALKTUNE_CACHE_MAX_MB", "2")
    now = time.time()
    ages = {  # name -> days since its last use
        "kernels_joints_0000000000000001.so": 2.0,  # generic, older than every specialised one
        "lanes_qp1_a19s1m47f1_0000000000000002.so": 1.5,  # an exact-derivative mode library: a run waits on it
        "kernels_qp_0000000000000003.so": C.STALE_DAYS + 1,  # stale: an older walktune's
        "special_joints_a19s0m47f1_0000000000000004.so": 1.0,
        "special_joints_a54s0m47f1_0000000000000005.so": 0.5,
    }
    for i, (name, days) in enumerate(ages.items()):
        lib = cache / name
        C.seal(_fake_lib(work, f"t{i}", 300_000), lib)  # 1.5 MB in all: below the cap, nothing goes
        os.utime(cache / (name + ".json"), (now - days * 86400, now - days * 86400))
    assert len(C.entries(cache)) == 5
    order = [lib.name for lib, _, _ in C.eviction_order(C.entries(cache), now)]
    assert order == ["kernels_qp_0000000000000003.so", "special_joints_a19s0m47f1_0000000000000004.so",
                     "special_joints_a54s0m47f1_0000000000000005.so", "kernels_joints_0000000000000001.so",
                     "lanes_qp1_a19s1m47f1_0000000000000002.so"]
    # 2.4 MB with a new generic library: the stale one and the older specialised one go (1.8 MB left)
    new = cache / "kernels_qp1_0000000000000006.so"
    C.seal(_fake_lib(work, "t5", 900_000), new)
    left = {lib.name for lib, _, _ in C.entries(cache)}
    assert left == {"kernels_joints_0000000000000001.so", "lanes_qp1_a19s1m47f1_0000000000000002.so",
                    "special_joints_a54s0m47f1_0000000000000005.so", new.name}
    assert not (cache / "kernels_qp_0000000000000003.so.json").exists()


def test_a_bad_cap_is_one_line():
    r = subprocess.run(CACHE + ["info"], capture_output=True, text=True, timeout=120, check=False,
                       env=dict(_env(Path("/nonexistent/cache")), WALKTUNE_CACHE_MAX_MB="lots"))
    assert r.returncode == 2 and "WALKTUNE_CACHE_MAX_MB='lots'" in _one_error(r)


@pytest.mark.slow  # about 12 s in the full run
def test_cache_info_and_clear(tmp_path):
    cache = _private(tmp_path)
    (cache / "notes.txt").write_text("mine")
    assert _run(SIM, cache).returncode == 0
    info = _run(CACHE + ["info", "--json"], cache)
    assert info.returncode == 0, info.stderr
    data = json.loads(info.stdout)
    assert data["path"] == str(cache) and data["private"] is None and data["compilers"] == []
    assert data["libraries"]["kernels"] >= 1 and data["bytes"] >= sum(p.stat().st_size for p in cache.glob("*.so"))
    text = _run(CACHE + ["info"], cache).stdout
    from walktune.codegen.cache import DEFAULT_MAX_MB

    assert f"path        {cache}" in text and "background  not running" in text
    assert f"of at most {DEFAULT_MAX_MB:.1f} MB" in text
    cleared = _run(CACHE + ["clear"], cache)
    assert cleared.returncode == 0 and cleared.stdout.startswith(f"cleared {cache}: "), cleared.stderr
    assert sorted(p.name for p in cache.iterdir()) == ["notes.txt"]  # only walktune's own files went
    assert json.loads(_run(CACHE + ["info", "--json"], cache).stdout)["libraries"] == {}
    assert _run(SIM, cache).returncode == 0  # and they are compiled again


@pytest.mark.slow  # about 1.9 s in the fast tier's measured run
def test_cache_clear_is_refused_while_a_background_compiler_runs(tmp_path):
    import walktune as wt
    from walktune.codegen import cache as C
    from walktune.codegen.job_data import params_to_data

    cache = _private(tmp_path)
    flags = [1, 1, 0, 0, 0, 0] + [0] * 6 + [1, 1, 0, 0, 0, 0] + [0, 1]
    (cache / "special-a.job").write_text(json.dumps(
        {"params": params_to_data(wt.Biped.default().params), "items": [["ideal", flags]]}))
    proc = subprocess.Popen([sys.executable, "-m", "walktune.codegen.specialize", str(cache)], env=_env(cache),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 60
        while not C.compilers(cache) and time.time() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert C.compilers(cache) == [proc.pid]
        info = _run(CACHE + ["info"], cache)
        assert f"background  compiling now (pid {proc.pid})" in info.stdout
        r = _run(CACHE + ["clear"], cache)
        assert r.returncode == 1 and f"kill {proc.pid}" in _one_error(r)
        assert (cache / "special-a.job").exists() or list(cache.glob("special_ideal_*"))
    finally:
        proc.communicate(timeout=600)
    assert proc.returncode == 0
    assert _run(CACHE + ["clear"], cache).returncode == 0 and not list(cache.glob("*.so"))


def test_tune_refuses_an_unsafe_cache_before_any_trial(tmp_path):
    cache = tmp_path / "cache"
    cache.mkdir()
    os.chmod(cache, 0o777)
    log = tmp_path / "s.log"
    r = _run(_ENTRY + ["tune", str(ROOT / "studies" / "quickstart.yaml"), "--storage", str(log), "--n-trials", "2",
                       "--workers", "2", "--no-progress"], cache)
    assert r.returncode == 2 and "writable by group and others" in _one_error(r)
    assert "FAIL" not in r.stderr + r.stdout and not log.exists()  # no trial was scored, nothing recorded


def _tiny_build(tmp: Path, calls: list) -> Path:
    """A real C library (gcc), as the optimiser's build writes one into its temporary folder."""
    calls.append(tmp)
    src = tmp / "tiny.c"
    src.write_text("double wt_tiny(double x) { return 2.0 * x + 1.0; }\n")
    out = tmp / "tiny.so"
    subprocess.run(["gcc", "-shared", "-fPIC", str(src), "-o", str(out)], check=True)
    return out


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc to build a real library")
@pytest.mark.parametrize("damage", ["empty", "truncated"])
def test_the_optimisers_cache_rebuilds_a_damaged_library(tmp_path, damage):
    """The optimiser's compiled flows go through `build_once` (seal, check, rebuild), like this library."""
    import ctypes

    from walktune.codegen.cache import UnsafeCacheError, build_once

    cache = _private(tmp_path)
    lib = cache / "optimize_tiny_0123456789abcdef.so"
    calls: list = []
    build_once(lib, lambda tmp: _tiny_build(tmp, calls))
    assert len(calls) == 1 and not calls[0].exists()  # built once, its folder removed
    build_once(lib, lambda tmp: _tiny_build(tmp, calls))
    assert len(calls) == 1  # checked and found good: not built again
    good = lib.read_bytes()
    lib.write_bytes(b"" if damage == "empty" else good[: len(good) // 3])
    build_once(lib, lambda tmp: _tiny_build(tmp, calls))
    assert len(calls) == 2
    fn = ctypes.CDLL(str(lib)).wt_tiny
    fn.restype, fn.argtypes = ctypes.c_double, [ctypes.c_double]
    assert fn(3.0) == 7.0
    os.chmod(cache, 0o775)
    with pytest.raises(UnsafeCacheError, match="writable by group"):
        build_once(lib, lambda tmp: _tiny_build(tmp, calls))
    assert len(calls) == 2



def test_a_library_is_hashed_once_and_a_changed_one_is_refused(tmp_path, monkeypatch):
    """The seal's hash is skipped while the library's identity (inode, size, mtime, ctime) is the recorded one;
    an edit of the same size with its mtime put back changes the ctime, so it is hashed again and refused."""
    from walktune.codegen import cache as C

    cache = _private(tmp_path)
    built = cache / "built.so"
    built.write_bytes(os.urandom(200_000))
    lib = cache / "kernels_test.so"
    C.seal(built, lib)
    hashed = []
    real = C._digest
    monkeypatch.setattr(C, "_digest", lambda p: hashed.append(p) or real(p))
    assert C.valid(lib) and len(hashed) == 1                    # just built: hashed, not recorded (RACY_S)
    assert "verified" not in json.loads((cache / "kernels_test.so.json").read_text())
    monkeypatch.setattr(C, "RACY_S", 0.05)
    time.sleep(0.1)                                             # its last change now a clock tick older than the hash
    assert C.valid(lib) and len(hashed) == 2                    # hashed, and its identity recorded
    assert C.valid(lib) and C.valid(lib) and len(hashed) == 2   # then not hashed again
    st = lib.stat()
    data = bytearray(lib.read_bytes())
    data[1000] ^= 0xFF
    with open(lib, "r+b") as fh:                                # the same size, in place (same inode)
        fh.write(data)
    os.utime(lib, ns=(st.st_atime_ns, st.st_mtime_ns))          # its mtime put back
    assert lib.stat().st_mtime_ns == st.st_mtime_ns and lib.stat().st_ino == st.st_ino
    assert not C.valid(lib) and len(hashed) == 3                # hashed again: refused and removed
    assert not lib.exists()


def test_deferred_specialized_requests_are_queued_at_the_end(tmp_path, monkeypatch):
    """Inside `Kernels.deferring_special` (the cycle optimiser) a mode's missing specialized library is
    requested but not queued; at the block's end the job appears in the cache with that mode. The test holds
    the background compiler's lock, so no compiler starts (the job waits for one)."""
    import fcntl

    import numpy as np

    import walktune as wt
    from walktune.codegen.cache import SPECIAL_LOCK
    from walktune.codegen.names import library_path, special_name
    from walktune.codegen.specialize import read_job
    from walktune.sim.kernels import Kernels

    cache = _private(tmp_path)
    monkeypatch.setenv("WALKTUNE_CACHE", str(cache))
    monkeypatch.setenv("WALKTUNE_SPECIALIZE", "1")
    biped = wt.Biped.default()
    ks = Kernels.for_biped(biped)
    flags = np.array([1.0, 0, 1, 0, 1, 1] + [0.0] * 6 + [1.0, 1, 0, 1, 0, 1] + [1.0, 0])  # a mode no run asked for
    so = library_path(biped, "joints", name=special_name("joints", flags))
    with open(cache / SPECIAL_LOCK, "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        with Kernels.deferring_special():
            assert ks.special_driver("joints", flags) is None  # missing: requested
            ks.request_special()  # what a rollout does at its end
            assert not list(cache.glob("special-*.job")) and not Path(str(so) + ".queued").exists()
        jobs = list(cache.glob("special-*.job"))
        assert len(jobs) == 1 and Path(str(so) + ".queued").exists()
        _, items = read_job(jobs[0])
        assert [(v, list(f)) for v, f, _ in items] == [("joints", [float(x) for x in flags])]


def test_deferred_optimized_compilers_start_at_the_end(tmp_path, monkeypatch):
    """Inside `Kernels.deferring_special` the background compilers of optimized generic libraries that a cold
    `ensure` would start (`compile_variants`' `later` items) are kept; at the block's end each starts
    (`build.spawn_later`), except one whose library appeared meanwhile: its C's folder is removed instead."""
    from walktune.codegen import build
    from walktune.codegen.cache import seal
    from walktune.sim.kernels import Kernels

    cache = _private(tmp_path)
    monkeypatch.setenv("WALKTUNE_CACHE", str(cache))
    started: list = []
    monkeypatch.setattr(build, "spawn", lambda *args: started.append(args))
    tmps = [cache / "build-a", cache / "build-b"]
    for t in tmps:
        t.mkdir()
    missing, there = cache / "kernels_joints_0123456789abcdef.so", cache / "kernels_qp1_0123456789abcdef.so"
    (tmps[1] / "built.so").write_bytes(os.urandom(1000))
    seal(tmps[1] / "built.so", there)
    with Kernels.deferring_special():
        Kernels._later.append(("gcc", tmps[0] / "wt_joints.c", "joints", tmps[0], missing, ("-O2",)))
        Kernels._later.append(("gcc", tmps[1] / "wt_qp1.c", "qp1", tmps[1], there, ("-O1",)))
        with Kernels.deferring_special():  # nested: nothing starts at the inner end
            pass
        assert started == []
    assert [a[4] for a in started] == [missing] and started[0][5] == ("-O2",)
    assert tmps[0].exists() and not tmps[1].exists()  # the started one's folder is its compiler's to remove
    assert Kernels._later == []
