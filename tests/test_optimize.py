"""walktune.optimize: the stride NLP's derivatives, its periodic orbit against
the hybrid simulator, a small verified optimisation, bad input."""
from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

import walktune as wt
from walktune.cli import main
from walktune.optimize.nlp import StrideNLP
from walktune.optimize.selection import GainSelection, load_selection, table_indices
from walktune.optimize.sequence import read_stride


@pytest.fixture(scope="module")
def ideal_stride(biped, table2):
    return read_stride(biped=biped, gains=table2, actuation="ideal", q0=wt.initial_state("fig4", biped))


def _four(gains):
    names = ("k_d2@1", "th_l@1", "k_d2@3", "th_b")
    st = np.array([gains.get(n) for n in names])
    return GainSelection(names, st, np.array([500, 60, 30, 82.0]), np.array([1000, 76, 200, 92.0]), "test")


def test_table_indices_match_the_kernels_gain_table(table2):
    """Each flat name's table entries change exactly when the gain does."""
    from walktune.optimize._sim import gain_table

    base = gain_table(table2)
    for name in ("th_b", "k_d1", "b_d3@2", "right.th_a@3", "left.k_d4@1"):
        changed = gain_table(table2.with_values({name: table2.get(name) * 1.5 + 1.0}))
        assert set(np.flatnonzero(changed != base)) == set(table_indices(name))


def test_stride_is_read_off_the_simulated_gait(ideal_stride):
    s = ideal_stride
    # Table II in ideal walks 0.789 m/s (README); the stride: two steps
    assert s.stride_length / s.period == pytest.approx(s.result.metrics["speed"], rel=0.01)
    kinds = [p.end_kind for p in s.phases]
    assert kinds.count("strike") == 2 and kinds[-1] == "strike"
    assert sum(p.duration for p in s.phases) == pytest.approx(s.period)


def test_constraint_jacobian_against_central_differences(biped, table2, ideal_stride):
    """The NLP's exact (AD) constraint Jacobian on a short segment (the first
    two phases of the stride, coarse steps) against central differences."""
    seg = dataclasses.replace(ideal_stride, phases=ideal_stride.phases[:2])
    nlp = StrideNLP(biped=biped, gains=table2, selection=_four(table2), stride=seg, actuation="ideal",
                    speed=0.81, h=0.02)
    _check_jacobian(nlp, n_phases=2)


def _check_jacobian(nlp, *, n_phases):
    """Columns of the NLP's AD constraint Jacobian at its start point (the
    gains, the durations, 40 random others) against central differences."""
    g = ca.Function("g", [nlp.w], [nlp.g])
    J = ca.Function("J", [nlp.w], [ca.jacobian(nlp.g, nlp.w)])
    w0 = nlp.w0.copy()
    Jv = np.array(J(w0))
    rng = np.random.default_rng(9)
    cols = list(range(nlp.nz)) + [nlp._index[f"tau{k}"][0] for k in range(n_phases)]
    cols += list(rng.choice(len(w0), 40, replace=False))
    for c in cols:
        eps = 1e-6 * max(1.0, abs(w0[c]))
        wp, wm = w0.copy(), w0.copy()
        wp[c] += eps
        wm[c] -= eps
        fd = (np.array(g(wp)).ravel() - np.array(g(wm)).ravel()) / (2 * eps)
        scale = max(1.0, np.abs(Jv[:, c]).max())
        assert np.abs(fd - Jv[:, c]).max() <= 1e-5 * scale, f"column {c}"


@pytest.fixture(scope="module")
def fast_stride(biped):
    """Table II's fast joints gains: their stride has two 'forward' phases."""
    from walktune.config.paths import repo_configs_dir

    gains = wt.Gains.from_yaml(repo_configs_dir() / "gains" / "table2_fast.yaml")
    # (20 s: a joints gait's stride read at 10 s is still ~0.06 off periodic, `refine.STRIDE_DURATION`)
    return gains, read_stride(biped=biped, gains=gains, actuation="joints", q0=wt.initial_state("fig4", biped),
                              duration=20.0)


@pytest.mark.slow  # about 2.3 s in the fast tier's measured run (all its cases)
def test_a_forward_phase_ends_at_the_guard_that_fired(biped, fast_stride):
    """The simulator names an event 'forward' when the legs' forward flags
    differ after it, whichever guard fired. In table2_fast's stride the right
    toe's slide ends there (its KKT multiplier reaches 0) while the left
    ankle, its knee short of the stop, has passed the hip unobserved: the
    forward guards are not armed. The NLP ends the phase at the sliding
    guard, its start point (the simulated gait) is an orbit to 1e-3, and its
    AD Jacobian on the segment of that phase and the next (a knee-stop
    impact) matches central differences."""
    from walktune.optimize.nlp import StrideNLP
    from walktune.optimize.selection import GainSelection
    from walktune.plant.layout import GUARDS

    gains, stride = fast_stride
    k = next(i for i, p in enumerate(stride.phases) if p.end_kind == "forward")
    names = ("k_d2@1", "th_l@2", "k_d4@2", "th_b")
    st = np.array([gains.get(n) for n in names])
    sel = GainSelection(names, st, 0.8 * st, 1.2 * st, "test")
    nlp = StrideNLP(biped=biped, gains=gains, selection=sel, stride=stride, actuation="joints", speed=None)
    assert GUARDS.name_of(nlp.phases[k].end_guard)[0] == "slide_lo"
    assert nlp.solution(nlp.w0).max_violation < 1e-3
    seg = dataclasses.replace(stride, phases=stride.phases[k:k + 2])
    assert seg.phases[1].impact
    _check_jacobian(StrideNLP(biped=biped, gains=gains, selection=sel, stride=seg, actuation="joints", speed=0.81,
                              h=0.02), n_phases=2)


def test_a_phase_no_guard_of_its_mode_can_end_is_a_start_gait_error(biped, table2, ideal_stride):
    """A phase whose event no armed guard of its mode is at (here: its end
    put on the torso-height guard, 0.44 m above the fall height: 4.4
    scaled) stops with the one-line StartGaitError, not a silently wrong
    NLP."""
    from walktune.optimize.sequence import StartGaitError
    from walktune.plant.layout import GUARDS

    ph = dataclasses.replace(ideal_stride.phases[0], guard_candidates=(GUARDS.index("fall", 0),))
    seg = dataclasses.replace(ideal_stride, phases=(ph, *ideal_stride.phases[1:2]))
    with pytest.raises(StartGaitError, match=r"phase 0 ends at a 'liftoff' event .* guard fall\[0\], is 4.4"):
        StrideNLP(biped=biped, gains=table2, selection=_four(table2), stride=seg, actuation="ideal", speed=0.81,
                  h=0.02)


def test_signature_compares_only_the_forward_flags_that_act():
    """A stance leg's or a bent swing leg's forward flag changes neither flow
    nor guards: the mode sequence ignores it (and 'forward' counts as
    'mode'); a free foot's flag with its knee at the stop does count."""
    from walktune.optimize.sequence import effective_fwd
    from walktune.plant.mode import Mode

    # right foot held, knee locked; left foot free, knee short of its stop
    assert effective_fwd(Mode(0b010011, 0, 0b01)) == effective_fwd(Mode(0b010011, 0, 0b10)) == 0
    # left foot free with the knee at its stop: state 4 (forward) or 3
    assert effective_fwd(Mode(0b110011, 0, 0b10)) == 0b10
    assert effective_fwd(Mode(0b110011, 0, 0b00)) == 0


@pytest.mark.parametrize("name", ["tuned_efficient", "table2_fast"])
@pytest.mark.slow  # about 2.5 s in the fast tier's measured run (all its cases)
def test_each_phase_mode_replays_the_simulated_gait(biped, name):
    """The mode read for each phase of a joints stride (with its sliding
    set), integrated by RK4 of the symbolic flow from the phase's simulated
    start state, reaches the simulator's own state at the phase's end. A
    wrong sliding set (the heel force kept held where the rollout let it
    slide) missed it by 0.5. table2_fast's stride has 'forward' phases (the
    mode after them freshly selected)."""
    from walktune.config.paths import repo_configs_dir
    from walktune.optimize._sim import FlowFactory, gain_table, plant_variant

    gains = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{name}.yaml")
    stride = read_stride(biped=biped, gains=gains, actuation="joints", q0=wt.initial_state("fig4", biped))
    assert any(p.mode.slide for p in stride.phases)  # the gait has sliding (qp) phases
    ff, res = FlowFactory(biped), stride.result
    x = ca.SX.sym("x", 18)
    for k, ph in enumerate(stride.phases):
        an = np.array(ff.model(ph.x_start[:9], ph.x_start[9:])[5]).ravel()
        f = ca.Function("f", [x], [ff.flow(x, ph.mode, ca.DM(gain_table(gains)), an, plant_variant(ph.mode, "joints"),
                                           False)])
        n = int(np.ceil(ph.duration / 0.001))
        h, xk = ph.duration / n, np.array(ph.x_start, float)
        for _ in range(n):
            xk = _rk4_step(f, xk, h)
        t_end = ph.t_start + ph.duration
        i = int(np.flatnonzero(np.abs(res.t - t_end) < 1e-12)[0])  # the state before the event's reset
        assert np.abs(xk - np.r_[res.q[i], res.qdot[i]]).max() < 1e-3, f"phase {k} ({ph.end_kind})"


def _rk4_step(f, x, h):
    k1 = np.array(f(x)).ravel()
    k2 = np.array(f(x + h / 2 * k1)).ravel()
    k3 = np.array(f(x + h / 2 * k2)).ravel()
    k4 = np.array(f(x + h * k3)).ravel()
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


@pytest.mark.slow
def test_periodic_orbit_repeats_in_the_hybrid_simulator(biped, table2, ideal_stride):
    """The NLP's periodic orbit (gains held, speed free: a feasibility
    problem), simulated by the hybrid simulator from its own initial state
    for 5 strides, repeats to 1e-4 at the right heel strikes."""
    sel = _four(table2)
    held = dataclasses.replace(sel, low=sel.start.copy(), high=sel.start.copy())
    nlp = StrideNLP(biped=biped, gains=table2, selection=held, stride=ideal_stride, actuation="ideal", speed=None,
                    objective="feasibility")
    sol = nlp.solve(max_iter=15, tol=1e-8)
    assert sol.max_violation < 1e-6, sol.status
    x0 = sol.X[0][:, 0]
    res = wt.simulate(biped, table2, x0[:9], qdot0=x0[9:], duration=5.2 * sol.period, actuation="ideal")
    assert res.status == "walking"
    S = np.array([np.r_[e.q[1:], e.qdot] for e in res.heel_strikes() if "heel_r" in e.detail])
    assert len(S) >= 5
    assert np.abs(np.diff(S, axis=0)).max() < 1e-4
    # and the simulated orbit is the NLP's (within its RK4 discretisation)
    assert np.abs(S[-1] - x0[1:]).max() < 1e-3
    # the largest Floquet multiplier of the NLP's monodromy (saltation through
    # the event constraints) against the simulator's own contraction: the
    # ratio of successive changes of the heel-strike state from fig4
    fq = nlp.floquet_max(sol.w)
    run = wt.simulate(biped, table2, wt.initial_state("fig4", biped), duration=10.0, actuation="ideal")
    H = np.array([np.r_[e.q[1:], e.qdot] for e in run.heel_strikes() if "heel_r" in e.detail])
    d = np.linalg.norm(np.diff(H, axis=0), axis=1)
    assert fq == pytest.approx(d[-1] / d[-2], abs=0.02)


@pytest.mark.slow
def test_small_optimisation_lowers_cot_and_verifies(biped, table2):
    """Four gains, ideal, 0.81 m/s, a loose tolerance, two rounds: the
    simulated gait of the result has a lower cot_positive than the start's
    NLP orbit and follows the NLP's orbit (`verify`)."""
    from walktune.optimize.refine import refine

    q0 = wt.initial_state("fig4", biped)
    rounds = []
    res = refine(biped=biped, gains=table2, selection=_four(table2), actuation="ideal", q0=q0, start_name="fig4",
                 speed=0.81, speed_tol=0.025, max_iter=8, tol=1e-3, rounds=2,
                 round_report=lambda r, x: rounds.append(x))
    assert res.verified, res.verification.summary() if res.verification else res.status
    sim = res.verification.sim
    assert sim["cot_stride"] < res.start["cot_stride"]
    assert abs(sim["speed"] - 0.81) <= 0.025 + 0.005
    assert sim["cot_stride"] == pytest.approx(res.nlp_cot, rel=0.02)
    # a second round starts on the simulated gait of the first round's verified gains
    assert len(rounds) == 2 and rounds[0].verified
    assert rounds[1].start["cot_stride"] == pytest.approx(rounds[0].verification.sim["cot_stride"], rel=1e-6)
    assert rounds[1].nlp_start_cot == pytest.approx(rounds[0].verification.sim["cot_stride"], rel=0.02)
    assert res.iterations == rounds[0].iterations + rounds[1].iterations


def test_candidates_include_the_best_iterates_near_the_orbit():
    """An IPOPT run that lowers its objective while leaving the orbit: the
    four lowest objectives lie at violations 2e-2 (their gaits walk
    elsewhere); the candidates add the four lowest among the iterates within
    1e-3 of an orbit, each once, and never the start (iteration 0)."""
    from walktune.optimize.refine import candidate_iterates

    rows = [(0, 0.147, 2e-5)] + [(i, 0.147 - 0.001 * i, 5e-5 * i) for i in range(1, 10)]
    rows += [(i, 0.13 - 0.001 * i, 2e-2) for i in range(10, 20)]
    rows = [(*r, np.full(3, r[0])) for r in rows]
    got = [it for it, w in candidate_iterates(rows, objective="cot", n=4)]
    assert got == [19, 18, 17, 16, 9, 8, 7, 6]
    # a feasibility round ranks by violation; an iterate in both lists comes once
    got = [it for it, w in candidate_iterates(rows, objective="feasibility", n=4)]
    assert got == [1, 2, 3, 4]


def test_verification_rejects_a_gait_outside_the_speed_band(biped, table2, ideal_stride):
    """Table II in ideal walks 0.789 m/s: it follows its own stride's orbit,
    and a target band that excludes its speed fails verification by name."""
    from walktune.optimize.verify import verify

    s = ideal_stride
    orbit = {"speed": s.stride_length / s.period, "cot_positive": 0.14, "period": s.period, "x0": s.x0}
    kw = dict(biped=biped, gains=table2, actuation="ideal", initials={"fig4": wt.initial_state("fig4", biped)},
              start="fig4", nlp_orbit=orbit, signature=s.signature())
    ok = verify(**kw, speed_band=(0.78, 0.80))
    assert ok.ok, ok.reasons
    bad = verify(**kw, speed_band=(0.80, 0.82))
    assert not bad.ok and len(bad.reasons) == 1 and "outside the target band [0.800, 0.820]" in bad.reasons[0]
    # another mode sequence (phase 2 of the NLP's with the right heel sliding): the reason names where
    sig = list(s.signature())
    sig[2] = (sig[2][0], sig[2][1] | 0b10, *sig[2][2:])
    other = verify(**{**kw, "signature": tuple(sig)}, speed_band=(0.78, 0.80))
    assert not other.ok and len(other.reasons) == 1
    assert f"phase 2: simulated act={sig[2][0]:06b} slide={s.signature()[2][1]:06b}" in other.reasons[0]
    assert f"the NLP's act={sig[2][0]:06b} slide={sig[2][1]:06b}" in other.reasons[0]


def test_verification_stopped_at_the_first_failure_is_the_full_ones_first_run(biped, table2, ideal_stride):
    """stop_at_failure: a gait outside the band from its first start state is refused after that run (the full
    verification's first reason, one run); one that passes ran from every start: the full verification."""
    from walktune.optimize.verify import verify

    s = ideal_stride
    orbit = {"speed": s.stride_length / s.period, "cot_positive": 0.14, "period": s.period, "x0": s.x0}
    kw = dict(biped=biped, gains=table2, actuation="ideal", start="fig4", nlp_orbit=orbit, signature=s.signature(),
              initials={n: wt.initial_state(n, biped) for n in ("fig5", "fig4")}, duration=6.0)
    full = verify(**kw, speed_band=(0.80, 0.82))
    screen = verify(**kw, speed_band=(0.80, 0.82), stop_at_failure=True)
    assert not full.ok and list(full.runs) == ["fig5", "fig4"] and full.reasons[0].startswith("from fig5")
    assert not screen.ok and list(screen.runs) == ["fig5"] and screen.reasons == full.reasons[:1]
    assert screen.runs["fig5"] == full.runs["fig5"]
    ok, ok_screen = (verify(**kw, speed_band=(0.7, 0.9), stop_at_failure=f) for f in (False, True))
    assert ok.ok, ok.reasons
    assert repr(ok_screen) == repr(ok)


def test_cli_unknown_gain_in_space_is_one_line_exit_2(tmp_path, capsys):
    space = tmp_path / "space.yaml"
    space.write_text("space:\n  k_d9@1: {low: 1, high: 2}\n")
    code = main(["optimize", "--actuation", "ideal", "--space", str(space), "--out", str(tmp_path / "o.yaml")])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and "k_d9@1" in err and "space.yaml" in err
    assert not (tmp_path / "o.yaml").exists()


def test_cli_start_gait_that_does_not_walk_exit_2(tmp_path, capsys, table2):
    bad = tmp_path / "falls.yaml"
    table2.with_values({"th_b": 40.0, "k_d1": 10.0}).to_yaml(bad)
    code = main(["optimize", "--gains", str(bad), "--actuation", "ideal", "--out", str(tmp_path / "o.yaml")])
    err = capsys.readouterr().err
    assert code == 2
    assert "does not walk" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o.yaml").exists()


def test_space_file_and_all(table2, tmp_path):
    space = tmp_path / "s.yaml"
    space.write_text("space:\n  k_d2@1: {low: 500, high: 900}\n  th_b: {low: 84, high: 91}\n")
    sel = load_selection(spec=str(space), start=table2, reference=table2)
    assert sel.names == ("k_d2@1", "th_b")
    sel = load_selection(spec="all", start=table2, reference=table2)
    assert "k_d3@3" not in sel.names and "th_l@4" not in sel.names  # 0 / unset in Table II: fixed
    i = sel.names.index("k_d2@1")
    assert (sel.low[i], sel.high[i]) == (175.0, 2800.0)
    i = sel.names.index("th_l@2")
    assert (sel.low[i], sel.high[i]) == (107.0, 137.0)
    assert np.allclose(sel.from_z(sel.to_z(sel.start)), sel.start)


# ---- checked before any work ------------------------------------------------------------


@pytest.mark.parametrize("args, expected", [
    (["--speed", "1e9"], "--speed 1e+09: expected a walking speed of at most 3 m/s"),
    (["--step", "10"], "--step 10: expected an RK4 step from 0.0001 to 0.05 s"),
    (["--step", "1e-6"], "--step 1e-06: expected an RK4 step from 0.0001"),
    (["--initial", "fig9"], "--initial fig9: unknown initial state; known: fig4, fig5, fig6"),
    (["--verify-initials", "fig5,fig7"], "--verify-initials fig7: unknown initial state"),
    (["--trial", "3"], "--trial 3: picks a trial of --from-study STUDY"),
])
@pytest.mark.slow  # about 5 s in the fast tier's measured run (all its cases)
def test_cli_bad_ranges_are_refused_before_any_work(tmp_path, args, expected):
    """`--speed 1e9` and `--step 10` ran (a start gait, a compile, IPOPT)
    before failing: each is one line, exit 2, within seconds, nothing written."""
    import subprocess
    import sys
    import time

    t0 = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "walktune.testing.cli", "optimize", *args, "--out",
                           str(tmp_path / "o.yaml")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip()
    assert len(err.splitlines()) == 1 and expected in err, err
    assert time.monotonic() - t0 < 60
    assert not any(tmp_path.iterdir())


def _readonly_folder(path):
    """A read-only tmpfs at `path` (root only; skip otherwise): a folder even root cannot write."""
    import subprocess

    path.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(path)], capture_output=True,
                          text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a read-only tmpfs here: {proc.stderr.strip() or proc.returncode}")
    return path


def test_cli_out_in_a_read_only_folder_is_refused_before_any_work(tmp_path, capsys):
    """A read-only --out discarded a verified result after minutes of IPOPT:
    now it is refused first (optimize --out, library --out-dir / work_dir)."""
    import subprocess

    ro = _readonly_folder(tmp_path / "ro")
    try:
        assert main(["optimize", "--actuation", "ideal", "--out", str(ro / "o.yaml")]) == 2
        err = capsys.readouterr().err
        assert f"--out {ro / 'o.yaml'}: cannot write there" in err and len(err.strip().splitlines()) == 1, err
        library = wt.config.repo_configs_dir().parent / "studies" / "speed_library.yaml"
        assert main(["library", str(library), "--out-dir", str(ro / "speeds"), "--speeds", "0.81"]) == 2
        err = capsys.readouterr().err
        assert f"--out-dir {ro / 'speeds'}: cannot write there" in err, err
        assert main(["library", str(library), "--work-dir", str(ro / "work"), "--out-dir", str(tmp_path / "e"),
                     "--speeds", "0.81"]) == 2
        assert f"--work-dir {ro / 'work'}: cannot write there" in capsys.readouterr().err
    finally:
        subprocess.run(["umount", str(ro)], check=True)
    assert not (tmp_path / "e").exists()


def test_cli_out_below_a_file_is_refused_before_any_work(tmp_path, capsys):
    (tmp_path / "file").write_text("")
    assert main(["optimize", "--out", str(tmp_path / "file" / "o.yaml")]) == 2
    assert "cannot write there" in capsys.readouterr().err


def test_from_study_errors_suggest_the_trial_option_that_exists(tmp_path, capsys, monkeypatch):
    """A study without a feasible trial says "pass --trial N": optimize has
    --trial now, and it picks the study's trial (checked before any work)."""
    import yaml

    from walktune.testing.fake import fake_rollout
    repo = wt.config.repo_configs_dir().parent
    data = yaml.safe_load((repo / "studies" / "quickstart.yaml").read_text())
    data.update(name="nofeasible", base_gains=str(repo / "configs" / "gains" / "table2.yaml"), n_trials=3,
                sampler="random", scenarios=[{"initial": "fig4", "duration": 6}])
    data["constraints"]["target_speed"] = {"value": 2.5, "tol": 0.01}  # no gait walks 2.5 m/s
    study = tmp_path / "s.yaml"
    study.write_text(yaml.safe_dump(data))
    log = str(tmp_path / "s.log")
    assert main(["tune", str(study), "--storage", log, "--no-progress"], rollout=fake_rollout) == 0
    capsys.readouterr()
    out = str(tmp_path / "o.yaml")
    assert main(["optimize", "--from-study", "nofeasible", "--storage", log, "--out", out]) == 2
    err = capsys.readouterr().err
    assert "no feasible trial" in err and "pass --trial N" in err, err
    assert main(["optimize", "--help"]) == 0
    assert "--trial N" in capsys.readouterr().out
    assert main(["optimize", "--from-study", "nofeasible", "--storage", log, "--trial", "99", "--out", out]) == 2
    assert "--trial = 99: study 'nofeasible' has no trial 99" in capsys.readouterr().err


# ---- signals and the time budget: real processes ----------------------------------------


def _optimize_process(tmp_path, *args, verbose=True):
    """`walktune [-v] optimize ARGS --out tmp/o.yaml` as a real process (its own session)."""
    import subprocess
    import sys

    return subprocess.Popen([sys.executable, "-m", "walktune.testing.cli", *(["-v"] if verbose else []),
                             "optimize", *args, "--out",
                             str(tmp_path / "o.yaml")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)


def _wait_for_line(proc, text, timeout):
    """Read proc's stderr until a line holds `text` (the lines read so far)."""
    import selectors
    import time

    lines, sel, end = [], selectors.DefaultSelector(), time.monotonic() + timeout
    sel.register(proc.stderr, selectors.EVENT_READ)
    while time.monotonic() < end:
        if sel.select(timeout=1.0):
            line = proc.stderr.readline()
            if not line:
                break
            lines.append(line)
            if text in line:
                return lines
    proc.kill()
    raise AssertionError(f"no line with {text!r} within {timeout} s: {''.join(lines)[-2000:]}")


_GUESS, _BUILD = "the NLP's initial guess", "building IPOPT's problem"


@pytest.mark.parametrize("actuation, gains, stage, signame", [
    ("ideal", "table2", _GUESS, "SIGINT"),
    ("ideal", "table2", _BUILD, "SIGTERM"),
    # joints: its IPOPT problem takes 15-30 s to build in one C++ call (and its flows minutes to compile once)
    pytest.param("joints", "tuned_efficient", _GUESS, "SIGTERM", marks=pytest.mark.slow),
    pytest.param("joints", "tuned_efficient", _BUILD, "SIGINT", marks=pytest.mark.slow),
])
def test_a_signal_while_the_nlp_is_built_ends_optimize_at_once(tmp_path, actuation, gains, stage, signame):
    """SIGINT / SIGTERM while the NLP's initial guess runs and while CasADi
    builds IPOPT's problem right after it (both were ignored for over 60 s:
    the build never returns to Python): the process ends within seconds
    with 130 / 143, says so in one line, writes nothing and leaves no
    process behind."""
    import signal
    import time

    proc = _optimize_process(tmp_path, "--actuation", actuation, "--gains", gains, "--max-iter", "2")
    try:
        _wait_for_line(proc, stage, timeout=1500)
        if stage == _BUILD:
            time.sleep(1.0)  # inside the C++ call
        sent = time.monotonic()
        proc.send_signal(getattr(signal, signame))
        _, err = proc.communicate(timeout=60)
        took = time.monotonic() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + getattr(signal, signame), err[-2000:]
    assert took < 10, took
    assert err.strip().splitlines()[-1] == "walktune: interrupted" and "Traceback" not in err, err[-2000:]
    assert "KeyboardInterrupt" not in err, err[-2000:]   # no CasADi warning about it either
    assert not (tmp_path / "o.yaml").exists()
    import subprocess

    left = subprocess.run(["pgrep", "-s", str(proc.pid)], capture_output=True, text=True).stdout.split()
    assert left == [], left   # its session (start_new_session) holds no process


@pytest.mark.slow  # about 14 s in the fast tier's measured run (all its cases)
def test_max_time_bounds_the_whole_command(tmp_path):
    """--max-time bounded only IPOPT: now the whole command (start gait,
    compile, guess, IPOPT, verification) ends within it plus one stage's
    overrun, with one line and nothing written: status 1 when the budget
    ran out, 2 when it cannot even hold the compile (refused before it)."""
    import time

    t0 = time.monotonic()
    proc = _optimize_process(tmp_path, "--actuation", "ideal", "--max-time", "8", verbose=False)
    out, err = proc.communicate(timeout=300)
    took = time.monotonic() - t0
    assert "Traceback" not in err, err[-2000:]
    if proc.returncode == 2:   # the ideal flows not compiled yet here: refused before the compile
        assert "--max-time 8: too short for this run: the optimiser's ideal flows must first be compiled" in err
    else:
        assert proc.returncode == 1, (out[-2000:], err[-2000:])
        assert "walktune: error: --max-time 8 s ran out before" in err or "walktune: --max-time 8 s ran out:" in err, err
        assert "nothing written" in out + err
    # one stage's overrun: under load an IPOPT iteration of this NLP took 43 s (3 s of CPU)
    assert took < 8 + 90, took
    assert not (tmp_path / "o.yaml").exists()


def test_the_compile_is_announced_with_its_measured_time_and_refused_when_the_budget_cannot_hold_it(
        tmp_path, monkeypatch, biped, capsys):
    """Before compiling the flows one line says how long it takes (the last
    compile's time here, recorded in the cache) or that they are cached; a
    --max-time that cannot hold the compile is refused before it starts
    (nothing compiled, nothing left in the cache folder)."""
    from walktune.optimize import _compiled, compile_time
    from walktune.optimize.budget import BudgetTooShort, Deadline
    from walktune.plant.variant import Actuation, PlantVariant

    IDEAL = PlantVariant(actuation=Actuation.IDEAL)

    monkeypatch.setattr(_compiled, "_LOADED", {})   # this process's loaded libraries: none yet
    _compiled.CompiledFlows.for_variant(biped, IDEAL)   # cached by the tests above
    assert "the optimiser's ideal flows: compiled before, cached in" in capsys.readouterr().err

    monkeypatch.setenv("WALKTUNE_CACHE", str(tmp_path))   # an empty cache: the flows must be compiled
    monkeypatch.setattr(_compiled, "_LOADED", {})
    assert compile_time.estimate(tmp_path, "ideal") == (compile_time.FIRST_ESTIMATE["ideal"], False)
    compile_time.record(tmp_path, "ideal", 123.4)
    assert compile_time.estimate(tmp_path, "ideal") == (123.4, True)
    with pytest.raises(BudgetTooShort, match=r"--max-time 5: too short for this run: the optimiser's ideal flows"
                                             r" must first be compiled for this machine, about 2 min \(the last"
                                             r" compile here took 123 s\)"):
        _compiled.CompiledFlows.for_variant(biped, IDEAL, deadline=Deadline.after(5))
    assert sorted(p.name for p in tmp_path.iterdir()) == [compile_time.COMPILE_TIMES]
    (tmp_path / compile_time.COMPILE_TIMES).write_text("{not json")   # a damaged record: the first estimate
    assert compile_time.estimate(tmp_path, "ideal") == (compile_time.FIRST_ESTIMATE["ideal"], False)
