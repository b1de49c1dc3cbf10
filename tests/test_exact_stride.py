"""The exact stride-map Jacobian (`walktune.stability.sensitivity.stride`) against
central differences of the same return map (the finite-difference oracle,
`walktune.stability.fixed_point.jacobian`, and the perturbed rollouts' event
states), on a whole stride of Table II `ideal` and tuned_efficient `joints`
and one event kind at a time."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import walktune as wt
from walktune.config import load_initial_states
from walktune.config.paths import repo_configs_dir
from walktune.stability.sensitivity.newton import REUSE_STEP, exact_linearization, find_fixed_point_exact
from walktune.stability.sensitivity.stride import crossing, step_start, stride_jacobian
from walktune.stability import prepare
from walktune.stability.fixed_point import jacobian
from walktune.stability.return_map import _previous_heel_landing, strikes_of

H = 1e-5
GAITS = {"ideal": ("table2", "fig4", "ideal"), "joints": ("tuned_efficient", "fig4", "joints"),
         "joints_fig5": ("table2_fast", "fig5", "joints")}
_CACHE: dict = {}


def _perturbed(P, z, i, step):
    """The stride rollout from z with coordinate i moved by step (the central differences' oracle)."""
    zz = z.copy()
    zz[i] += step
    return P.rollout(zz, 1.12 * P.period_guess + 0.05)


def _gait(name):
    """(P, z, exact StrideJacobian, [(event kinds, post-event states) of the rollouts at z +- H e_j])."""
    if name not in _CACHE:
        gfile, init, mode = GAITS[name]
        biped = wt.Biped.default()
        g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
        contact = load_initial_states()[init].contact
        P, z = prepare(biped, g, wt.initial_state(init, biped), actuation=mode, touching=contact)
        if name == "joints_fig5":  # a stride of the settled gait: it has leg-state ('forward') events
            r = wt.simulate(biped, g, wt.initial_state(init, biped), duration=6.0, actuation=mode, touching=contact,
                            options=wt.SimOptions(integrator=wt.Integrator.RK4))
            last = strikes_of(r.events, "r")[-1]
            z = P.coords.reduce(last.q, last.qdot)
        J = stride_jacobian(P, z)
        fd = []
        for j in range(P.dim):
            row = []
            for sign in (1, -1):
                res = _perturbed(P, z, j, sign * H)
                n = len(J.events)
                row.append(([f"{e.kind}:{e.detail}" for e in res.events[:n]],
                            np.array([np.r_[e.q, e.qdot] for e in res.events[:n]])))
            fd.append(row)
        _CACHE[name] = (P, z, J, fd)
    return _CACHE[name]


@pytest.mark.parametrize("name", ["ideal", "joints"])
def test_whole_stride_matches_central_differences(name):
    P, z, J, _ = _gait(name)
    lin = jacobian(P, z, h=H)
    assert lin.ok and J.crossing.ok
    assert np.array_equal(J.crossing.z, lin.center.z)          # the same rollout, the same image
    assert J.crossing.indicators == lin.center.indicators       # step_time from the same landing
    scale = np.abs(lin.A).max()
    assert np.abs(J.A - lin.A).max() <= 1e-6 * scale
    assert np.abs(J.C - lin.C).max() <= 1e-6 * np.abs(lin.C).max()
    assert J.min_cosine > 1e-6 and J.degenerate_impacts == 0
    # the multipliers: the exact floquet_max against the oracle's, and Table II ideal's push decay (fig4: 0.259)
    mu = np.abs(np.linalg.eigvals(J.A)).max()
    assert mu == pytest.approx(np.abs(np.linalg.eigvals(lin.A)).max(), abs=1e-5)
    if name == "ideal":
        assert mu == pytest.approx(0.259, abs=2e-3)


def _event_case(name, kind):
    P, z, J, fd = _gait(name)
    j = next(i for i, k in enumerate(J.events) if k.startswith(kind))
    cols = []
    for (kp, xp), (km, xm) in fd:
        assert kp[:j + 1] == km[:j + 1] == list(J.events[:j + 1])  # the same event sequence up to it
        cols.append((xp[j] - xm[j]) / (2 * H))
    return J.per_event[j], np.column_stack(cols)


@pytest.mark.parametrize("name, kind", [
    ("joints", "touchdown"),         # a toe lands on a foot already on the ground: impact of eq. (5)
    ("ideal", "strike"),             # a heel strike of a foot in flight: impact of eq. (5)
    ("ideal", "knee_stop"),          # a knee reaches its stop: impact on the knee row
    ("ideal", "liftoff"),            # a held normal force reaching zero
    ("joints", "mode:act=110011"),   # a held force reaching zero under eq. (15): a sliding constraint starts
    ("joints", "mode:act=010011"),   # a sliding constraint's multiplier ends it
    pytest.param("joints_fig5", "forward", marks=pytest.mark.slow),  # a leg-state change (3 -> 4: the free leg
])                                                                     # passes the hip); a 6 s run and 12 strides
def test_each_event_kind_matches_central_differences(name, kind):
    exact, fd = _event_case(name, kind)
    assert np.abs(exact - fd).max() <= 1e-6 * np.abs(fd).max()


def test_newton_with_the_exact_jacobian():
    P, z, _, _ = _gait("ideal")
    fp = find_fixed_point_exact(P, z + 1e-4)
    assert fp.converged and fp.residual <= 1e-10 and fp.iterations >= 1
    lin = exact_linearization(P, fp.z)
    assert lin.ok and lin.h == 0.0
    assert np.abs(P(fp.z).z - fp.z).max() <= 1e-9


@pytest.mark.slow  # two exact fixed points
def test_newton_reusing_the_last_jacobian_for_a_short_step():
    P, z, _, _ = _gait("ideal")
    fp = find_fixed_point_exact(P, z, reuse_step=1e-3)
    exact = find_fixed_point_exact(P, z)
    assert fp.converged and exact.converged
    # the reused DP was taken within |dz| <= 1e-3 of z*: its multipliers are off by O(|dz|) only
    mu = np.abs(np.linalg.eigvals(fp.linearization.A)).max()
    assert mu == pytest.approx(np.abs(np.linalg.eigvals(exact.linearization.A)).max(), abs=1e-4)


def test_cli_method_exact_refuses_the_step_section(capsys):
    """An explicit --method exact on the step section (or with a robot profile) is one line, exit 2; without
    --method the command picks fd there itself (the exact Jacobian is the stride section's, of the paper's actuators)."""
    from walktune.cli import main

    assert main(["stability", "--gains", "table2", "--actuation", "ideal", "--section", "step", "--quick",
                 "--method", "exact"]) == 2
    err = capsys.readouterr().err
    assert "--method exact --section step" in err and "--method fd" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert main(["stability", "--method", "exactly"]) == 2
    assert "exactly" in capsys.readouterr().err
    assert main(["stability", "--method", "exact", "--robot", "human_scale", "--quick"]) == 2
    err = capsys.readouterr().err
    assert "--method exact --robot human_scale" in err and len(err.strip().splitlines()) == 1


def _ev(t, kind, detail):
    return SimpleNamespace(t=t, kind=kind, detail=detail)


def test_the_step_begins_at_the_last_landing_not_at_a_bouncing_heels_restrike():
    """A stride from the section whose heels bounce (as robot_v0.81's under human_scale: each landing's heel
    strikes again 15 ms later): the right landing's own re-strike at 0.015 s, the left landing at 0.6 s and its
    re-strike at 0.615 s, the next right landing at 1.2 s. The step that ends there began at the left landing
    (0.6 s: step_time 0.6 s), the return map's rule (`_previous_heel_landing`, what the fd path's crossing
    takes); the rule over every heel strike took the re-strike (0.585 s)."""
    events = [_ev(0.005, "liftoff", "heel_r"), _ev(0.0149, "strike", "toe_l"), _ev(0.015, "strike", "heel_r"),
              _ev(0.3, "liftoff", "toe_l"), _ev(0.6, "strike", "heel_l"), _ev(0.605, "liftoff", "heel_l"),
              _ev(0.615, "strike", "toe_l,heel_l"), _ev(0.9, "knee_stop", "knee_r"), _ev(1.2, "strike", "heel_r")]
    i = step_start(events)
    assert i == 4 and events[i].t == _previous_heel_landing(events, 1.2) == 0.6
    assert step_start(events[:4] + events[-1:]) is None          # no landing in the stride: its own strike, t = 0
    assert _previous_heel_landing(events[:4] + events[-1:], 1.2) == 0.0


def test_a_stride_from_a_rollout_of_about_its_period_is_the_return_maps():
    """The exact path's rollouts last 1.02 x the expected stride time + 0.02 s (the return map's first one:
    1.12 x its guess + 0.05 s): the fixed RK4 steps up to the strike are the same, so the crossing is P(z)'s
    and the Jacobian the one traced on the return map's length, to the last bit; a too short guess falls back
    to the return map's rollouts."""
    P, z, J, _ = _gait("joints")
    ref = P(z)
    for period in (J.crossing.period, 0.5 * P.period_guess):
        c = crossing(P, z, period=period)
        assert c.ok and np.array_equal(c.z, ref.z) and c.period == ref.period and c.indicators == ref.indicators
    long = stride_jacobian(P, z, period=(1.12 * P.period_guess + 0.05 - 0.02) / 1.02)  # the map's own length
    assert np.array_equal(long.A, J.A) and np.array_equal(long.C, J.C) and long.steps == J.steps


def test_a_floquet_analysis_keeps_the_dp_of_a_last_step_below_reuse_step():
    """The Fig. 5 gait in joints from `prepare`'s warm-up: Newton's last step is about 3e-9 (residuals 7e-5,
    2.7e-9, 5e-12), below REUSE_STEP, so the DP it was solved with is kept (one replay fewer). It agrees with
    the exact DP at the returned z* to REUSE_STEP's bound (1.3 x REUSE_STEP x max |A|) and with central
    differences at z* to the oracle's 1e-6."""
    gfile, init, mode = GAITS["joints_fig5"]
    biped = wt.Biped.default()
    g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
    P, z0 = prepare(biped, g, wt.initial_state(init, biped), actuation=mode,
                    touching=load_initial_states()[init].contact)
    fp = find_fixed_point_exact(P, z0, reuse_step=REUSE_STEP)
    kept = fp.linearization
    assert fp.converged and kept is not None and 0 < np.linalg.norm(kept.z - fp.z) < REUSE_STEP
    at = exact_linearization(P, fp.z)
    assert np.abs(kept.A - at.A).max() <= 1.3 * REUSE_STEP * np.abs(at.A).max()
    fd = jacobian(P, fp.z, h=H)
    assert np.abs(kept.A - fd.A).max() <= 1e-6 * np.abs(fd.A).max()


def test_a_score_skips_the_rollout_confirming_a_step_below_the_tolerance():
    """A study's floquet_max score of the Fig. 5 gait in joints, seeded by a 10 s trial rollout's last right
    landing (residuals 2e-4, then 1.2e-8 > tol = 1e-8; the next step is 8e-9): with confirm=False the search
    ends at that step without its rollout, with the same DP (the same floquet_max, to the bit) and one rollout
    fewer; the skipped rollout, run here, confirms the predicted residual (<= tol)."""
    from walktune.stability.return_map import BipedReturnMap

    gfile, init, mode = GAITS["joints_fig5"]
    biped = wt.Biped.default()
    g = wt.Gains.from_yaml(repo_configs_dir() / "gains" / f"{gfile}.yaml")
    res = wt.simulate(biped, g, wt.initial_state(init, biped), duration=10.0, actuation=mode,
                      touching=load_initial_states()[init].contact)
    hits = strikes_of(res.events, "r")
    runs = {}
    for confirm in (True, False):
        P = BipedReturnMap(biped=biped, gains=g, actuation=mode, q_ref=hits[-1].q, qdot_ref=hits[-1].qdot,
                           period_guess=hits[-1].t - hits[-2].t)
        fp = find_fixed_point_exact(P, P.coords.reduce(hits[-1].q, hits[-1].qdot), tol=1e-8, max_iter=6,
                                    reuse_step=1e-4, confirm=confirm)
        runs[confirm] = (fp, P.calls)
    (full, n_full), (short, n_short) = runs[True], runs[False]
    assert full.converged and short.converged and n_short == n_full - 1
    assert full.history[:2] == short.history[:2] and 1e-8 < full.history[1] < 1e-7
    assert np.array_equal(short.linearization.A, full.linearization.A)
    assert np.linalg.norm(short.z - full.z) < 1e-8
    assert short.residual <= 1e-9 and np.linalg.norm(P(short.z).z - short.z) <= 1e-8  # the prediction holds


def _bouncing():
    """(P, z, exact StrideJacobian, the run) of the v1.20 gait from fig5 in `joints` (fixed RK4 steps): its left
    heel lands at 1.3211 s and strikes again 0.4 ms later, within the first stride from the right landing."""
    if "bouncing" not in _CACHE:
        from walktune.config import resolve_gains_path
        from walktune.stability.return_map import BipedReturnMap

        biped = wt.Biped.default()
        g = wt.Gains.from_yaml(resolve_gains_path("v1.20"))
        run = wt.simulate(biped, g, wt.initial_state("fig5"), duration=2.5, actuation="joints",
                          options=wt.SimOptions(integrator=wt.Integrator.RK4))
        a, b = strikes_of(run.events, "r")[:2]
        P = BipedReturnMap(biped=biped, gains=g, actuation="joints", q_ref=a.q, qdot_ref=a.qdot,
                           period_guess=b.t - a.t)
        z = P.coords.reduce(a.q, a.qdot)
        _CACHE["bouncing"] = (P, z, stride_jacobian(P, z), run)
    return _CACHE["bouncing"]


def test_a_bouncing_heels_stride_times_its_step_from_the_landing_as_the_return_map():
    """Under the paper's world: the v1.20 gait from fig5 in joints (fixed RK4 steps) lands its left heel at
    1.3211 s and strikes it again 0.4 ms later, within its first stride (from the right landing at 0.043 s). The
    exact crossing's step_time is the return map's (from the left landing: 0.8946 s, not from the re-strike:
    0.8942 s), and its derivative matches central differences of the return map's step_time to 2e-6 of its
    largest entry (timed from the re-strike it was 0.6 off: 5.0e-3 against 1.2e-2 in its first entry; with the
    move onto the ground differentiated to first order only, 5.1e-5 off at h = 3e-5 and 1e-5 alike). Not 1e-6: that is below this
    oracle's noise. The re-strike's time carries the round-off of its gap over its gap rate (about 2e-12 s, see
    the next test) into every later event time, which central differences divide by 2 h: 1.0e-7 s per unit of z
    at h = 3e-5 (1.3e-6 of the largest entry, 0.079, a difference of two event times whose own derivatives
    reach 1.2), 4.1e-6 at 1e-5; at h = 1e-4 three coordinates change the stride's first event (on the other
    eight the differences at 1e-4 agree to 5e-8 s)."""
    from walktune.sim.landings import restrikes

    P, z, J, run = _bouncing()
    a, b = strikes_of(run.events, "r")[:2]
    assert [e.detail for e in restrikes(run.events) if a.t < e.t < b.t] == ["heel_l"]
    c = P(z)
    assert J.crossing.indicators == c.indicators and c.indicators["step_time"] == pytest.approx(0.8946, abs=1e-4)
    assert list(J.events).count("strike:heel_l") == 2
    h, fd = 3e-5, []
    for j in range(P.dim):
        dz = np.zeros(P.dim)
        dz[j] = h
        fd.append((P(z + dz).indicators["step_time"] - P(z - dz).indicators["step_time"]) / (2 * h))
    assert np.abs(J.C[1] - fd).max() <= 2e-6 * np.abs(fd).max()


@pytest.mark.slow  # 44 rollouts of a stride
def test_a_heels_quick_restrike_event_tangent_matches_central_differences():
    """The re-strike of the bouncing heel (`_bouncing`; 0.43 ms after its landing, at a gap rate of 9.1e-5 m/s
    against 1.05 m/s at the landing: g_x f / |g_x| |f| = 1.2e-7, above the grazing limit 1e-9). Its event time
    shifts by dt = -(g_x V) / (g_x f), a small numerator over a small rate: the gap and its rate start at zero
    after the landing's move onto the ground and impact, so the move's derivative must be exact, not first
    order (that one left its time tangent 2.1e-6 off and the state after it 1.1e-4 off, at h = 3e-5 and 1e-5 alike).

    The oracle, central differences of the perturbed rollouts, carries the time's own round-off: the gap's
    (1.6e-16 m) over its rate, about 2e-12 s, which moves the state after the event along its rate w (up to
    263 per s) and reaches 2.9e-6 of the tangent's largest entry at h = 3e-5 (1/h below, h^2 above; at 1e-4 the
    stride's first event changes). So the test splits the tangent V along the event's own direction: the time's
    tangent (at h = 3e-5: 5.5e-8 measured) and the state's tangent at the event's own time, V - w dt (against
    the differences of x - w t, in which the time's round-off cancels: 3.7e-8 at h = 1e-5), both within 3e-7 of
    their largest entries."""
    P, z, J, _ = _bouncing()
    j = [i for i, k in enumerate(J.events) if k == "strike:heel_l"][1]
    w, V, dt = J.per_event_rate[j], J.per_event[j], J.per_event_time[j]
    for h, check in ((3e-5, "time"), (1e-5, "state")):
        cols = []
        for i in range(P.dim):
            pair = []
            for sign in (1, -1):
                res = _perturbed(P, z, i, sign * h)
                assert [f"{e.kind}:{e.detail}" for e in res.events[:j + 1]] == list(J.events[:j + 1])
                e = res.events[j]
                pair.append(np.r_[e.q, e.qdot, e.t])
            cols.append((pair[0] - pair[1]) / (2 * h))
        fd = np.column_stack(cols)
        fx, ft = fd[:18], fd[18]
        if check == "time":
            assert np.abs(dt - ft).max() <= 3e-7 * np.abs(ft).max()
        else:
            fixed = fx - np.outer(w, ft)
            assert np.abs((V - np.outer(w, dt)) - fixed).max() <= 3e-7 * np.abs(fx).max()
