"""Storage faults end in one line, never a traceback: a storage folder that
does not exist, a full disk (a real tmpfs), a read-only filesystem (a real
read-only bind mount), and journal records the reader would reject. Every
command runs as a real `walktune` process on the fake rollout
(`walktune.testing.cli`)."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
import yaml

from walktune.config import repo_configs_dir
from walktune.testing.journal_faults import FAULTS
from walktune.testing.processes import CLI

TABLE2 = repo_configs_dir() / "gains" / "table2.yaml"


def _study(folder, name="flt", storage=None, n_trials=3):
    data = yaml.safe_load((repo_configs_dir().parent / "studies" / "quickstart.yaml").read_text())
    data.update(name=name, base_gains=str(TABLE2), n_trials=n_trials, scenarios=[{"initial": "fig4", "duration": 6}])
    data["sampler"] = {"name": "random"}
    if storage is not None:
        data["storage"] = storage
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _run(argv, cwd, timeout=180):
    env = {k: v for k, v in os.environ.items() if k != "WALKTUNE_STORAGE"}
    return subprocess.run([sys.executable, "-c", CLI, *map(str, argv)], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd, env=env)


def _one_error_line(run, *, status=2):
    err = run.stderr.strip()
    assert run.returncode == status, (run.returncode, run.stdout, run.stderr)
    assert "Traceback" not in err and "\n" not in err and err.startswith("walktune: error:"), err
    return err


# ---- a storage folder that does not exist ---------------------------------------------


@pytest.mark.parametrize("storage, workers", [
    (None, 1),  # the default, results/studies.log
    ("results/library/pareto.log", 1),  # as studies/pareto_cot_floquet.yaml names it
    ("results/library/pareto.log", 2),
    ("sqlite:///results/db/studies.db", 1),
])
@pytest.mark.slow  # about 8 s in the fast tier's measured run (all its cases)
def test_tune_makes_a_missing_storage_folder_and_says_so(tmp_path, storage, workers):
    empty = tmp_path / "empty"  # outside the checkout, nothing in it
    empty.mkdir()
    study = _study(tmp_path, storage=storage)
    run = _run(["tune", study, "--no-progress", "--workers", workers], empty)
    assert run.returncode == 0, run.stderr
    assert "3 complete trials" in run.stdout
    path = (storage or "results/studies.log").removeprefix("sqlite:///")
    folder = path.rsplit("/", 1)[0]
    made = [line for line in run.stderr.splitlines() if "made the folder" in line]
    assert made == [f"made the folder {folder} for the storage {storage or 'results/studies.log'}"], run.stderr
    assert "Traceback" not in run.stderr and (empty / path).is_file()
    # the next run finds the folder: nothing more to say
    run = _run(["tune", study, "--no-progress", "--n-trials", "4"], empty)
    assert run.returncode == 0 and "made the folder" not in run.stderr, run.stderr
    assert _run(["studies"] + (["--storage", storage] if storage else []), empty).returncode == 0


@pytest.mark.slow  # about 3 s in the fast tier's measured run (all its cases)
def test_readers_of_a_missing_storage_give_one_line_and_create_nothing(tmp_path):
    for storage in ("nowhere/studies.log", "sqlite:///nowhere/studies.db"):
        for argv in (["studies", "--storage", storage], ["best", "flt", "--storage", storage],
                     ["export", "flt", "--storage", storage, "-o", "o.yaml"], ["storage", "check", storage]):
            err = _one_error_line(_run(argv, tmp_path))
            assert f"'{storage}': no such storage" in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# ---- a full disk: a real tmpfs of 2 MB ------------------------------------------------


def _mount(args):
    """Run mount(8) (we run as root in CI); the reason when it cannot, else None."""
    import shutil

    if shutil.which("mount") is None:
        return "no mount(8) here"
    run = subprocess.run(["mount", *map(str, args)], capture_output=True, text=True)
    return None if run.returncode == 0 else f"cannot mount ({' '.join(run.stderr.split()) or 'not root'})"


def _umount(path):
    subprocess.run(["umount", "-l", str(path)], capture_output=True)


class Disk:
    """A tmpfs of 2 MB mounted at `path`; `fill(leave)` fills it to `leave` bytes of room."""

    def __init__(self, path):
        self.path = path

    def fill(self, leave=0):
        import os

        filler = self.path / "filler"
        fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600)
        try:
            for chunk in (65536, 4096, 1):  # unbuffered: every byte the disk takes, then nothing
                try:
                    while True:
                        os.write(fd, b"\0" * chunk)
                except OSError:
                    pass
        finally:
            os.close(fd)
        if leave:
            os.truncate(filler, max(0, filler.stat().st_size - leave))

    def free(self):
        (self.path / "filler").unlink(missing_ok=True)

    def leftovers(self):
        """Temporary or partial files left on the disk (names starting with '.', or .torn-* of 0 bytes)."""
        found = []
        for p in self.path.rglob("*"):
            if p.name.startswith(".") or (".torn-" in p.name and p.stat().st_size == 0):
                found.append(p.name)
        return found


@pytest.fixture
def disk(tmp_path):
    mount_point = tmp_path / "full"
    mount_point.mkdir()
    reason = _mount(["-t", "tmpfs", "-o", "size=2m", "tmpfs", mount_point])
    if reason:
        pytest.skip(f"a full disk needs a real tmpfs: {reason}")
    try:
        yield Disk(mount_point)
    finally:
        _umount(mount_point)


def _no_room_line(run, *, where):
    """The run ended on the full disk with ONE line naming a file under `where`; returns it."""
    err = run.stderr
    lines = [line for line in err.splitlines() if line.startswith("walktune: error:")]
    assert run.returncode == 1, (run.returncode, run.stdout[-500:], err[-2000:])
    assert "Traceback" not in err and "During handling" not in err, err
    assert len(lines) == 1, err
    others = [line for line in err.splitlines() if line and line not in lines and "elapsed" not in line]
    assert not others, err  # nothing but the one line (and progress bars)
    line = lines[0]
    assert str(where) in line and "No space left on device" in line and "intact" in line, line
    return line


def _count(log, name="flt"):
    import optuna

    storage = optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(log)))
    states = [t.state.name for t in optuna.load_study(study_name=name, storage=storage).trials]
    return states.count("COMPLETE"), states.count("RUNNING")


@pytest.mark.parametrize("workers", [1, 2])
@pytest.mark.parametrize("leave", [0, 24 * 1024])  # full before the run, or full during it
@pytest.mark.slow  # about 10 s in the fast tier's measured run (all its cases)
def test_tune_on_a_full_disk_is_one_line_and_keeps_every_trial(tmp_path, disk, workers, leave):
    log = disk.path / "studies.log"
    study = _study(tmp_path, n_trials=2)
    assert _run(["tune", study, "--storage", log, "--no-progress"], tmp_path).returncode == 0
    before = log.read_bytes()
    disk.fill(leave)
    run = _run(["--fake-delay", "0.02", "tune", study, "--storage", log, "--no-progress", "--n-trials", "400",
                "--workers", workers], tmp_path)
    line = _no_room_line(run, where=log)
    # the append that found the disk full, or (a worker after another's cut append) the repair that cannot
    # keep the cut record aside: either way the journal is named and said intact
    assert "cannot append to the journal" in line or "the journal is unchanged" in line, line
    assert log.read_bytes().startswith(before)  # every record stored before is there, byte for byte
    assert not disk.leftovers()
    # with room again, the study resumes where it stopped, and ends with exactly the trials asked for
    disk.free()
    complete_then, _ = _count(log) if leave else (2, 0)
    assert complete_then >= 2
    run = _run(["tune", study, "--storage", log, "--no-progress", "--n-trials", complete_then + 3,
                "--workers", workers], tmp_path)
    assert run.returncode == 0, run.stderr
    assert _count(log) == (complete_then + 3, 0)
    check = _run(["storage", "check", log], tmp_path)
    assert check.returncode == 0 and "ok" in check.stdout, check.stdout


@pytest.mark.slow  # about 1.8 s in the fast tier's measured run
def test_repair_on_a_full_disk_leaves_no_partial_backup(tmp_path, disk):
    log = disk.path / "studies.log"
    study = _study(tmp_path, n_trials=2)
    assert _run(["tune", study, "--storage", log, "--no-progress"], tmp_path).returncode == 0
    good = log.read_bytes()
    log.write_bytes(good + b'{"op_code": 4, "worker_id": "cut-by-the-dis')  # a record cut by a full disk
    torn = log.read_bytes()
    disk.fill(0)
    for argv in (["storage", "repair", log], ["tune", study, "--storage", log, "--no-progress", "--n-trials", 3]):
        run = _run(argv, tmp_path)
        line = _no_room_line(run, where=log)
        assert "cannot keep the bad last line" in line and "the journal is unchanged" in line, line
        assert log.read_bytes() == torn and not list(disk.path.glob("*.torn-*")), list(disk.path.iterdir())
    disk.free()
    run = _run(["storage", "repair", log], tmp_path)
    assert run.returncode == 0 and "moved it to" in run.stdout, run.stdout
    [backup] = disk.path.glob("studies.log.torn-*")
    assert backup.read_bytes() == torn[len(good):] and log.read_bytes() == good


def _writers(tmp_path, full):
    """(name, argv) of every command that writes, each writing onto the full disk `full`."""
    import yaml as _yaml

    log = tmp_path / "studies.log"
    lib = _yaml.safe_load((repo_configs_dir().parent / "studies" / "speed_library.yaml").read_text())
    lib.update(base_gains=str(TABLE2), speeds=[2.5], first_speed=2.5, trials_per_speed=2, max_trials=2,
               work_dir=str(full / "work"), out_dir=str(full / "speeds"))
    lib.pop("per_speed", None)
    lib["sampler"]["popsize"] = 4
    (tmp_path / "lib.yaml").write_text(_yaml.safe_dump(lib))
    return {
        "simulate --out": ["simulate", "--duration", "1", "--out", full / "sim"],
        "animate": ["animate", "--duration", "0.3", "--out", full / "walk.gif"],
        "compare --out": ["compare", TABLE2, "--duration", "1", "--scenarios", "fig4", "--out", full / "cmp"],
        "export": ["export", "flt", "--storage", log, "--trial", "0", "-o", full / "best.yaml"],
        "studies --plot": ["studies", "--storage", log, "--plot", full / "convergence.png"],
        "stability --out": ["stability", "--quick", "--out", full / "stab"],
        "push --out": ["push", "--sim-duration", "5", "--window", "0.5", "--out", full / "push"],
        "library": ["library", tmp_path / "lib.yaml", "--no-progress"],
    }


@pytest.mark.parametrize("name", ["simulate --out", "animate", "compare --out", "export", "studies --plot",
                                  "stability --out", "push --out", "library"])
@pytest.mark.slow  # about 15 s in the fast tier's measured run (all its cases)
def test_every_writer_on_a_full_disk_is_one_line(tmp_path, disk, name):
    assert _run(["tune", _study(tmp_path, n_trials=2), "--storage", tmp_path / "studies.log", "--no-progress"],
                tmp_path).returncode == 0
    argv = _writers(tmp_path, disk.path)[name]
    disk.fill(0)
    _no_room_line(_run(argv, tmp_path, timeout=300), where=disk.path)
    assert not disk.leftovers(), disk.leftovers()


# ---- a read-only filesystem: a real read-only bind mount ------------------------------


@pytest.fixture
def archive(tmp_path):
    """A folder holding a journal with a study, bind-mounted read-only at tmp_path/'ro' (as root, where
    chmod does not stop writes), or closed to writing with chmod (a user who cannot mount)."""
    source, ro = tmp_path / "src", tmp_path / "ro"
    source.mkdir()
    ro.mkdir()
    study = _study(tmp_path, n_trials=3)
    assert _run(["tune", study, "--storage", source / "studies.log", "--no-progress"], tmp_path).returncode == 0
    (source / "studies.log.walktune-lock").unlink()
    reason = _mount(["--bind", source, ro])
    if reason and os.geteuid() != 0:  # a user who cannot mount: a folder closed to writing is the same test
        source.chmod(0o555)
        try:
            yield source / "studies.log", study, "Permission denied"
        finally:
            source.chmod(0o755)
        return
    if reason:
        pytest.skip(f"a read-only filesystem needs a bind mount: {reason}")
    try:
        reason = _mount(["-o", "remount,ro,bind", ro])
        if reason:
            pytest.skip(f"a read-only filesystem needs a read-only remount: {reason}")
        probe = subprocess.run(["touch", ro / "probe"], capture_output=True)
        assert probe.returncode != 0  # really read-only, also for root
        yield ro / "studies.log", study, "Read-only file system"
    finally:
        _umount(ro)


@pytest.mark.slow  # about 3 s in the fast tier's measured run (all its cases)
def test_a_journal_on_a_read_only_filesystem_lists_shows_and_exports(tmp_path, archive):
    log, study, why = archive
    before = sorted(p.name for p in log.parent.iterdir())
    run = _run(["studies", "--storage", log], tmp_path)
    assert run.returncode == 0 and "flt" in run.stdout and run.stderr == "", run.stderr
    run = _run(["best", "flt", "--storage", log], tmp_path)
    assert run.returncode == 0 and "trial #" in run.stdout, run.stderr
    run = _run(["export", "flt", "--storage", log, "--trial", "0", "-o", tmp_path / "out.yaml"], tmp_path)
    assert run.returncode == 0 and (tmp_path / "out.yaml").is_file(), run.stderr
    run = _run(["storage", "check", log], tmp_path)
    assert run.returncode == 0 and "ok, " in run.stdout and "1 studies readable" in run.stdout, run.stderr
    assert sorted(p.name for p in log.parent.iterdir()) == before
    # writers say in one line that they cannot write there
    for argv in (["storage", "repair", log], ["tune", study, "--storage", log, "--no-progress", "--n-trials", 5]):
        run = _run(argv, tmp_path)
        err = run.stderr.strip()
        assert run.returncode == 1 and "\n" not in err and "Traceback" not in err, err
        assert why in err and str(log) in err, err


# ---- journal records the reader would reject ------------------------------------------

@pytest.fixture(scope="module")
def good_journal(tmp_path_factory):
    folder = tmp_path_factory.mktemp("good")
    study = _study(folder, n_trials=3)
    assert _run(["tune", study, "--storage", folder / "studies.log", "--no-progress"], folder).returncode == 0
    return (folder / "studies.log").read_bytes(), study


def _bad_line_number(good: bytes, damaged: bytes) -> int:
    """The 1-based number of the first line of `damaged` that is not the good file's."""
    ours, theirs = good.split(b"\n")[:-1], damaged.split(b"\n")
    theirs = theirs[:-1] if theirs[-1] == b"" else theirs
    differ = [i for i, line in enumerate(theirs) if i >= len(ours) or line != ours[i]]
    return differ[0] + 1 if differ else len(theirs)  # the same lines: only the last newline is missing


@pytest.mark.parametrize("fault", FAULTS, ids=[f.name for f in FAULTS])
@pytest.mark.slow  # about 34 s in the fast tier's measured run (all its cases)
def test_check_finds_every_record_a_reader_rejects_and_readers_name_the_line(tmp_path, good_journal, fault):
    good, study = good_journal
    log = tmp_path / "studies.log"
    damaged = fault.apply(good)
    log.write_bytes(damaged)
    line = _bad_line_number(good, damaged)
    readers = (["studies", "--storage", log], ["best", "flt", "--storage", log],
               ["export", "flt", "--storage", log, "--trial", "0", "-o", tmp_path / "out.yaml"])
    check = _run(["storage", "check", log], tmp_path)
    assert check.returncode == 1 and "Traceback" not in check.stderr, (check.stdout, check.stderr)
    assert f"{log}: line {line}" in check.stdout and "ok" not in check.stdout.split(":")[1], check.stdout
    for argv in readers:
        run = _run(argv, tmp_path)
        if fault.readable:
            assert run.returncode == 0, run.stderr
            continue
        err = _one_error_line(run)
        assert f"{log}: line {line}" in err, err
        assert ("walktune storage repair" in err) == fault.tail, err
    assert log.read_bytes() == damaged  # no reader wrote anything
    repair = _run(["storage", "repair", log], tmp_path)
    if not fault.tail:  # corrupt in the middle: nothing to repair without losing records, said by every tool
        err = _one_error_line(repair)
        assert f"{log}: line {line}: not a journal record" in err and "corrupt in the middle" in err, err
        err = _one_error_line(_run(["tune", study, "--storage", log, "--no-progress"], tmp_path))
        assert f"{log}: line {line}" in err
        assert log.read_bytes() == damaged
        return
    assert repair.returncode == 0 and "1 studies readable" in repair.stdout, (repair.stdout, repair.stderr)
    kept = log.read_bytes()
    assert kept == (good if fault.readable or damaged.startswith(good) else damaged[:damaged.rfind(b"\n") + 1])
    backups = list(tmp_path.glob("studies.log.torn-*"))
    assert [b.read_bytes() for b in backups] == ([] if fault.readable else [damaged[len(kept):]])
    after = _run(["storage", "check", log], tmp_path)
    assert after.returncode == 0 and "ok" in after.stdout, after.stdout
    for argv in readers:
        assert _run(argv, tmp_path).returncode == 0


@pytest.mark.parametrize("fault", [f for f in FAULTS if f.tail and not f.readable], ids=lambda f: f.name)
@pytest.mark.slow  # about 4 s in the fast tier's measured run (all its cases)
def test_a_writer_moves_a_bad_last_line_aside_and_continues(tmp_path, good_journal, fault):
    good, study = good_journal
    log = tmp_path / "studies.log"
    damaged = fault.apply(good)
    log.write_bytes(damaged)
    run = _run(["tune", study, "--storage", log, "--no-progress", "--n-trials", 5], tmp_path)
    assert run.returncode == 0 and "5 complete trials" in run.stdout, run.stderr
    warning = [line for line in run.stderr.splitlines() if "moved it to" in line]
    assert len(warning) == 1 and "Traceback" not in run.stderr, run.stderr
    assert _run(["storage", "check", log], tmp_path).returncode == 0
    assert log.read_bytes().startswith(damaged[:damaged.rfind(b"\n", 0, len(damaged) - 1) + 1]
                                       if not damaged.startswith(good) else good)
