"""Terrain profiles (`walktune.ground`): parsing, the profile's formula
against finite differences and its statistics, the kernels' contact
geometry against independent numpy, and rollouts on the terrain."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import walktune as wt
from walktune.ground import MAX_STEPS, Terrain, parse_terrain
from walktune.plant.terrain import N_TP, profile, terrain_entries
from walktune.sim.surface import touchdown_gaps

from _energy import energy_balance
from _states import SETS, consistent_state


# parsing ---------------------------------------------------------------------
@pytest.mark.parametrize("spec", ["flat", "slope:3", "slope:-2.5", "ramp:4", "steps:0.01@1.2,-0.02@2.5",
                                  "rough:sigma=0.01,corr=0.3,seed=7"])
def test_spec_round_trip(spec):
    t = parse_terrain(spec)
    assert parse_terrain(t.spec) == t
    assert t.spec == spec


@pytest.mark.parametrize("spec, words", [
    ("bumpy", "unknown kind 'bumpy'"), ("slop:3", "did you mean 'slope'"),
    ("rough:sigma=-0.01,corr=0.3,seed=1", "sigma = -0.01"), ("rough:sigma=0.01,corr=0,seed=1", "corr = 0"),
    ("rough:sigma=0.01,corr=0.3", "missing seed"), ("rough:sigma=0.01,corr=0.3,seed=x", "seed = 'x'"),
    ("steps:0.01", "expected HEIGHT@X"), ("slope:abc", "not a number"), ("slope:60", "between -45 and 45"),
    ("steps:" + ",".join(f"0.01@{i}" for i in range(MAX_STEPS + 1)), f"at most {MAX_STEPS} steps"),
    ("flat:1", "takes no parameters"),
    ("rough:sigma=0.01,corr=0.3,sigma=0.02,seed=1", "sigma given twice (sigma=0.01 and 'sigma=0.02')"),
])
def test_bad_spec_is_one_line(spec, words):
    with pytest.raises(ValueError) as err:
        parse_terrain(spec)
    msg = str(err.value)
    assert "\n" not in msg and words in msg and msg.startswith(f"terrain {spec!r}")


def test_bad_terrain_on_the_command_line_exits_2(capsys):
    from walktune import cli

    for spec in ("bumpy", "rough:sigma=-1,corr=0.3,seed=1"):
        assert cli.main(["simulate", "--terrain", spec]) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and "--terrain" in err and "Traceback" not in err


# the profile -------------------------------------------------------------------
def _d(terrain, x):
    """The kernels' profile d(x) (CasADi, the P entries of the terrain), evaluated numerically."""
    xi = ca.SX.sym("xi")
    tp = ca.SX.sym("tp", N_TP)
    f = ca.Function("d", [xi, tp], [profile(xi, tp)])
    vec = terrain_entries(terrain)["terrain"]
    return np.array([float(f(v, vec)) for v in np.atleast_1d(x)])


@pytest.mark.parametrize("spec", ["steps:0.03@0.5,-0.01@0.9", "rough:sigma=0.01,corr=0.2,seed=3", "ramp:5"])
def test_kernel_profile_is_the_numpy_profile_and_derivatives_are_finite_differences(spec):
    t = parse_terrain(spec)
    x = np.linspace(-1.0, 2.0, 61)
    assert np.allclose(_d(t, x), t.height(x), rtol=0, atol=1e-14)
    h = 1e-6
    assert np.allclose(t.slope(x), (t.height(x + h) - t.height(x - h)) / (2 * h), rtol=1e-6, atol=1e-6)
    assert np.allclose(t.curvature(x), (t.slope(x + h) - t.slope(x - h)) / (2 * h), rtol=1e-5, atol=1e-4)


def test_steps_are_steep_smooth_ramps_of_the_stated_height():
    t = parse_terrain("steps:0.05@1.0")
    assert t.height(0.9) == pytest.approx(0.0, abs=1e-12) and t.height(1.1) == pytest.approx(0.05, abs=1e-12)
    assert t.height(1.0) == pytest.approx(0.025)
    assert math.degrees(math.atan(t.slope(1.0))) == pytest.approx(78.7, abs=0.1)  # 0.05 / (2 * 5 mm)


def test_rough_profile_has_the_stated_rms_and_a_gaussian_correlation():
    x = np.linspace(-2000.0, 2000.0, 400001)
    sigma, corr = 0.01, 0.3
    rms = [np.sqrt(np.mean(parse_terrain(f"rough:sigma={sigma},corr={corr},seed={s}").height(x) ** 2))
           for s in range(5)]
    assert np.allclose(rms, sigma, rtol=5e-3)  # measured: within 8.2e-4 of sigma for these seeds (was 5e-2)
    # the ensemble autocorrelation at lags r is sigma^2 exp(-r^2 / (2 L^2)) (the Gaussian spectrum)
    lags = np.array([0.0, 0.5 * corr, corr, 2 * corr])
    acf = np.zeros(len(lags))
    seeds = range(200)
    for s in seeds:
        f = parse_terrain(f"rough:sigma={sigma},corr={corr},seed={s}").fourier
        acf += [(f[:, 0] ** 2 / 2 * np.cos(f[:, 1] * r)).sum() for r in lags]  # the series' own autocorrelation
    acf /= len(seeds) * sigma ** 2
    assert np.allclose(acf, np.exp(-lags ** 2 / (2 * corr ** 2)), atol=0.03)


def test_same_seed_same_profile_other_seed_other_profile():
    x = np.linspace(0, 5, 101)
    a, b, c = (parse_terrain(f"rough:sigma=0.01,corr=0.3,seed={s}") for s in (4, 4, 5))
    assert np.array_equal(a.height(x), b.height(x)) and a == b
    assert not np.allclose(a.height(x), c.height(x))


# the kernels' contact geometry -------------------------------------------------
def _model(biped, terrain):
    from walktune.codegen.functions import plant_of

    ent = terrain_entries(terrain)
    F = plant_of(biped).F_model_ground  # the ground variants' model

    def at(q, qd):
        out = F(q, qd, ent["slope"], ent["terrain"])
        return [np.array(o, float).squeeze() if o.shape[1] == 1 else np.array(o, float) for o in out]
    return at


@pytest.mark.parametrize("spec", ["rough:sigma=0.02,corr=0.15,seed=2", "steps:0.02@0.05"])
def test_rows_of_eq3_follow_the_profile(biped, spec):
    """Normal rows: the gradient of the gap (y - h(x)) / sqrt(1 + h'^2) (numpy,
    finite differences); no-slip rows: the point's velocity along the local
    tangent (1, h') / |(1, h')|; Adot qdot: d(A qdot)/dt by finite differences."""
    terrain = parse_terrain(spec)
    at = _model(biped, terrain)
    rng = np.random.default_rng(1)
    names = ("toe_r", "heel_r", "toe_l", "heel_l")
    for _ in range(3):
        q = wt.initial_state("fig5", biped) + rng.normal(0, 0.03, 9)
        qd = rng.normal(0, 0.5, 9)
        M, hG, A, Adq, gaps, s, r, fall = at(q, qd)

        def gap_np(qq):
            P = biped.points(qq)
            return np.array([terrain.gap(*P[n]) for n in names])

        def vel_np(qq, h=1e-6):
            P0, P1 = biped.points(qq - h * qd), biped.points(qq + h * qd)
            return {n: (P1[n] - P0[n]) / (2 * h) for n in names}
        assert np.allclose(gaps[:4], gap_np(q), atol=1e-13)
        h = 1e-6
        assert np.allclose(A[:4] @ qd, (gap_np(q + h * qd) - gap_np(q - h * qd)) / (2 * h), atol=1e-7)
        P = biped.points(q)
        v = vel_np(q)
        tw = {n: np.array([1.0, terrain.slope(P[n][0])]) / math.hypot(1.0, terrain.slope(P[n][0])) for n in names}
        assert np.allclose(A[4:8] @ qd, [tw[n] @ v[n] for n in names], atol=1e-7)
        # Adot qdot = d(A(q) qdot)/dt at fixed qdot
        hh = 1e-5
        Ap, Am = at(q + hh * qd, qd)[2], at(q - hh * qd, qd)[2]
        assert np.allclose(Adq[:8], (Ap[:8] - Am[:8]) @ qd / (2 * hh), atol=1e-5)


@pytest.mark.parametrize("height", [0.05, -0.05, 0.02])
def test_the_torsos_fall_height_is_its_height_above_the_ground_below_it(biped, height):
    """The torso's fall guard (the model's fall[0]) is y - h(x) of its CoM (numpy), also over a step's
    steep ramp, where the gap scaled like a contact point's, (y - h) / sqrt(1 + h'^2), would put a
    torso 1.2 m up below h_min (0.8 m); the knees keep the contact points' gap."""
    q = wt.initial_state("fig4", biped)
    x, y = biped.points(q)["com"]
    terrain = parse_terrain(f"steps:{height}@{x}")
    assert abs(terrain.slope(x)) >= 0.5 * abs(height) / 0.005 * 0.99  # the ramp's steepest point
    fall = _model(biped, terrain)(q, np.zeros(9))[7]
    assert fall[0] == pytest.approx(y - float(terrain.height(x)), abs=1e-12)
    assert fall[0] > 0.8 > float(terrain.gap(x, y))
    for k, name in ((1, "knee_r"), (2, "knee_l")):
        assert fall[k] == pytest.approx(float(terrain.gap(*biped.points(q)[name])), abs=1e-12)


def test_a_walk_over_a_step_falls_only_when_its_torso_is_low(biped):
    """v0.81 in `joints` walks up a 3 cm step at x = 2 m; at a 5 cm step it stubs its toe and falls, and
    at the located fall its torso CoM is h_min = 0.8 m above the ground below it (before, the scaled gap
    ended both walks at 2.9 s with the torso CoM 1.28 m up, over the step's ramp)."""
    from walktune.config import resolve_gains_path

    gains = wt.Gains.from_yaml(resolve_gains_path("v0.81"))
    q0 = wt.initial_state("fig4", biped)
    up3 = wt.simulate(biped, gains, q0, duration=6.0, terrain=parse_terrain("steps:0.03@2"))
    assert up3.status == "walking", up3.reason
    assert biped.points(up3.q[-1])["com"][0] > 3.0  # past the step
    terrain = parse_terrain("steps:0.05@2")
    up5 = wt.simulate(biped, gains, q0, duration=6.0, terrain=terrain)
    assert up5.status == "fell" and "torso" in up5.reason, up5.reason
    x, y = biped.points(up5.q[-1])["com"]
    assert y - float(terrain.height(x)) == pytest.approx(0.8, abs=1e-6)


def test_flat_and_line_geometry_is_the_line_models(biped):
    """With no profile, the profile model's rows, gaps and Adot qdot are the
    line model's expressions, bit for bit."""
    for slope in (0.0, math.radians(3)):
        at = _model(biped, Terrain(kind="slope", slope_deg=3) if slope else None)
        q, qd = consistent_state(biped, ("heel_r", "toe_l"), seed=3, slope=slope)
        A_line, b_line = biped.constraint_rows(q, qd, slope)
        A, Adq, gaps = at(q, qd)[2:5]
        assert np.array_equal(A, A_line) and np.array_equal(-Adq, b_line)
        assert np.array_equal(gaps, biped.gaps(q, slope))


def test_internal_forces_of_eq15_on_a_profile_give_the_pseudoinverse(biped):
    """u of eq. (15) (the general internal forces of the "_ground" variants,
    on a profile and on flat ground, and the line's explicit pairs and
    triads on flat ground) is X^+ y computed by numpy, for every kind of
    contact set."""
    from walktune.codegen.functions import plant_of
    from walktune.model.symbolic import joint_matrix
    from walktune.plant.acceleration import row_flags

    E = joint_matrix()
    B = plant_of(biped)
    rng = np.random.default_rng(5)
    for spec, torques in (("flat", B.F_torques), ("flat", B.F_torques_ground),
                          ("rough:sigma=0.02,corr=0.2,seed=1", B.F_torques_ground)):
        terrain = parse_terrain(spec)
        at = _model(biped, terrain)
        for k, names in enumerate(SETS):
            if terrain.profiled:  # the general internal forces hold at any configuration
                q, qd = wt.initial_state("fig5", biped) + rng.normal(0, 0.02, 9), rng.normal(0, 0.3, 9)
            else:  # the line's explicit ones for points on the line
                q, qd = consistent_state(biped, names, seed=k)
            M, A, s = (at(q, qd)[i] for i in (0, 2, 5))
            act = np.array([float(c in names) for c in ("toe_r", "heel_r", "toe_l", "heel_l", "knee_r", "knee_l")])
            f = np.array(row_flags(ca.DM(act))).ravel()
            Qd = rng.normal(0, 50, 9)
            u = np.array(torques(M, A, f, act, s, Qd)[0]).ravel()
            R = np.linalg.cholesky(M).T
            rows = np.flatnonzero(f)
            C = A[rows] @ np.linalg.inv(R)
            N = np.eye(9) - np.linalg.pinv(C) @ C
            Rt = np.linalg.inv(R.T)
            X, y = N @ Rt @ E, N @ Rt @ Qd
            assert np.allclose(u, np.linalg.pinv(X, rcond=1e-10) @ y, atol=1e-6 * (1 + np.abs(u).max())), (spec, names)


# rollouts on terrain -------------------------------------------------------------
@pytest.mark.parametrize("spec,gains,actuation", [
    ("rough:sigma=0.01,corr=0.3,seed=1", "table2", "ideal"),
    # seed 3: a toe released with 8 nm of drift strikes again within 1 ms
    ("rough:sigma=0.01,corr=0.3,seed=3", "table2", "ideal"),
    ("rough:sigma=0.01,corr=0.3,seed=3", "tuned_efficient", "joints"),
    ("steps:0.01@0.9,-0.01@2.2", "table2", "ideal"),
])
def test_touch_downs_are_on_the_terrain(biped, spec, gains, actuation):
    """Every touch-down's point is on the terrain: |gap| < 1e-9 m (the
    gap from the independent numpy profile). An arrival fires at gap =
    -THR_GAP (1e-9 m) and the point is then moved onto the ground before
    the impact (`walktune.sim.surface`), also when a contact released with
    drift (a few nm inside) strikes again."""
    terrain = parse_terrain(spec)
    res = wt.simulate(biped, wt.Gains.from_yaml(wt.config.resolve_gains_path(gains)),
                      wt.initial_state("fig4", biped), duration=3.0, actuation=actuation, terrain=terrain)
    gaps = touchdown_gaps(biped=biped, result=res, terrain=terrain)
    assert len(gaps) >= 4 and max(gaps) < 1e-9, max(gaps)
    assert res.metrics.terrain == spec


def test_touchdown_gaps_reads_the_named_points_of_the_touch_down_events(biped):
    """`touchdown_gaps` takes the foot points a 'strike' / 'touchdown' event
    names (not its knees, not other events' points) at the event's q: on a
    3 degree line their gaps are the closed form y cos(a) - x sin(a)."""
    from types import SimpleNamespace

    from walktune.sim.result import Event

    q = wt.initial_state("fig4", biped)
    z = np.zeros(9)
    events = [Event(0.1, "strike", "heel_r", q, z), Event(0.2, "liftoff", "toe_l", q, z),
              Event(0.3, "touchdown", "toe_l,knee_r", q + 0.01 * np.eye(9)[1], z), Event(0.4, "knee_stop", "knee_l", q, z)]
    a = math.radians(3.0)
    gaps = touchdown_gaps(biped=biped, result=SimpleNamespace(events=events), terrain=parse_terrain("slope:3"))
    want = [abs(p[1] * math.cos(a) - p[0] * math.sin(a))
            for p in (biped.points(q)["heel_r"], biped.points(q + 0.01 * np.eye(9)[1])["toe_l"])]
    assert np.allclose(gaps, want, rtol=1e-12, atol=1e-15) and len(gaps) == 2, (gaps, want)


def test_same_seed_same_rollout(biped, table2):
    runs = [wt.simulate(biped, table2, wt.initial_state("fig4", biped), duration=2.0, actuation="ideal",
                        terrain=parse_terrain("rough:sigma=0.01,corr=0.3,seed=11")) for _ in range(2)]
    assert np.array_equal(runs[0].q, runs[1].q) and runs[0].metrics.speed == runs[1].metrics.speed


def test_slope_is_short_for_the_terrain_slope(biped, table2):
    q0 = wt.initial_state("fig4", biped)
    a = wt.simulate(biped, table2, q0, duration=2.0, actuation="ideal", slope=math.radians(3))
    b = wt.simulate(biped, table2, q0, duration=2.0, actuation="ideal", terrain=parse_terrain("slope:3"))
    assert np.array_equal(a.q, b.q) and a.metrics.terrain == b.metrics.terrain == "slope:3"
    with pytest.raises(ValueError, match="give the slope as the terrain"):
        wt.simulate(biped, table2, q0, duration=1.0, slope=0.05, terrain=parse_terrain("rough:sigma=0.01,corr=0.3,seed=1"))


@pytest.mark.slow
@pytest.mark.parametrize("deg", [3.0, -3.0])
def test_table2_on_the_profile_path_agrees_with_the_line(biped, table2, deg):
    """Table II in `ideal` on the slope as a height profile (ramp:DEG: normals
    and tangents from h', the general internal forces) within 0.5 % of the
    straight line (slope:DEG), speed and cot_positive."""
    q0 = wt.initial_state("fig4", biped)
    line = wt.simulate(biped, table2, q0, duration=10.0, actuation="ideal", terrain=parse_terrain(f"slope:{deg:g}"))
    prof = wt.simulate(biped, table2, q0, duration=10.0, actuation="ideal", terrain=parse_terrain(f"ramp:{deg:g}"))
    assert line.status == prof.status == "walking"
    for key in ("speed", "cot_positive"):
        assert prof.metrics[key] == pytest.approx(line.metrics[key], rel=5e-3)


# the command line ------------------------------------------------------------------
def test_cli_terrain_on_simulate_and_the_bad_combinations(capsys):
    import json

    from walktune import cli

    assert cli.main(["simulate", "--gains", "table2", "--actuation", "ideal", "--duration", "1.5", "--json",
                     "--terrain", "steps:0.005@0.6"]) == 0
    assert json.loads(capsys.readouterr().out)["terrain"] == "steps:0.005@0.6"
    assert cli.main(["simulate", "--slope", "3", "--terrain", "flat", "--duration", "1"]) == 2
    assert "give one of them" in capsys.readouterr().err
    assert cli.main(["stability", "--terrain", "rough:sigma=0.01,corr=0.3,seed=1"]) == 2
    assert "a ground that repeats" in capsys.readouterr().err


def test_study_scenarios_take_a_terrain(tmp_path):
    from walktune.errors import ConfigError
    from walktune.tuning.spec import load_study_spec

    base = ("name: t\nbase_gains: tuned_efficient\nn_trials: 1\nspace: {k_d2@1: {low: 740, high: 920}}\n"
            "objectives: [{minimize: cot}]\n")
    path = tmp_path / "s.yaml"
    path.write_text(base + "scenarios: [{initial: fig4, duration: 2, terrain: 'steps:0.01@1'}]\n")
    spec = load_study_spec(path)
    assert spec.scenarios[0].terrain == "steps:0.01@1" and spec.scenarios[0].ground().steps == ((0.01, 1.0),)
    assert spec.scenarios[0].to_dict()["terrain"] == "steps:0.01@1"
    path.write_text(base + "scenarios: [{initial: fig4, terrain: 'rough:sigma=-1,corr=1,seed=1'}]\n")
    with pytest.raises(ConfigError) as err:
        load_study_spec(path)
    assert "terrain" in str(err.value) and "sigma = -1" in str(err.value) and "\n" not in str(err.value)


def test_animation_draws_the_terrain(tmp_path, biped):
    from walktune.animation import render_animation

    q = np.tile(wt.initial_state("fig5", biped), (3, 1))
    out = render_animation(biped=biped, t=np.array([0.0, 0.05, 0.1]), q=q, active=np.zeros(3, dtype=np.int64),
                           path=tmp_path / "a.gif", fps=20, terrain=parse_terrain("steps:0.05@0.2"))
    assert out.stat().st_size > 0


# the friction a gait needs -------------------------------------------------------------
def test_friction_ratio_is_per_foot_over_its_held_points():
    from walktune.plant.layout import AUX
    from walktune.sim.metrics import friction_ratio

    aux = np.zeros((3, AUX.size))
    lam = AUX.slice("lam").start
    # sample 0: right foot flat (toe 300 N, heel 100 N, no-slip 80 N on the toe's row), left toe 50 N / -30 N
    aux[0, lam:lam + 8] = [300, 100, 50, 0, 80, 0, -30, 0]
    # sample 1: the left toe nearly unloaded (below 2 % of M g): its ratio does not count
    aux[1, lam:lam + 8] = [500, 0, 1.0, 0, -150, 0, 5.0, 0]
    # sample 2: nothing held: ignored
    aux[2, lam:lam + 8] = [900, 0, 0, 0, 900, 0, 0, 0]
    active = np.array([0b0111, 0b0101, 0])
    weight = 75 * 9.81
    assert friction_ratio(aux, active, weight) == pytest.approx(max(80 / 400, 30 / 50, 150 / 500))
    assert math.isnan(friction_ratio(aux[2:], active[2:], weight))


def test_rollout_reports_the_friction_it_needed(biped, table2):
    """max_friction_ratio is the largest per-foot |F_t| / F_n of the rollout's
    own contact forces (recomputed sample by sample from result.forces)."""
    for spec in ("flat", "slope:8"):
        res = wt.simulate(biped, table2, wt.initial_state("fig4", biped), duration=3.0, actuation="ideal",
                          terrain=parse_terrain(spec))
        best = 0.0
        for F, act in zip(res.forces, res.active):
            for foot in (0, 1):
                pts = [2 * foot + k for k in (0, 1) if act >> (2 * foot + k) & 1]
                fn, ft = sum(F[i] for i in pts), sum(F[4 + i] for i in pts)
                if pts and fn >= 0.02 * biped.params.M * biped.params.g:
                    best = max(best, abs(ft) / fn)
        assert best > 0 and res.metrics.max_friction_ratio == pytest.approx(best, rel=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("spec", ["flat", "slope:-3", "rough:sigma=0.005,corr=0.3,seed=1", "steps:0.005@6.0"])
def test_energy_closes_in_joints_on_every_terrain(biped, spec):
    """Over the window [5, 10] s: the actuators' net work of eq. (15) (the
    integrated work integrals) = the change of mechanical energy + the
    kinetic energy lost in the impacts of eq. (5), within 1 % of the net work."""
    gains = wt.Gains.from_yaml(wt.config.resolve_gains_path("tuned_efficient"))
    res = wt.simulate(biped, gains, wt.initial_state("fig4", biped), duration=10.0, actuation="joints",
                      terrain=parse_terrain(spec))
    assert res.status == "walking"
    e = energy_balance(biped, res, t0=5.0, t1=10.0)
    assert e.impact_loss > 0
    assert abs(e.work - e.change - e.impact_loss) < 0.01 * abs(e.work)


def test_sweep_runs_on_a_geometric_slope(capsys):
    import json

    from walktune import cli

    argv = ["sweep", "--gains", "table2", "--actuation", "ideal", "--grid", "k_d2@1=700:700:100",
            "--sim-duration", "3", "--workers", "1", "--json"]
    assert cli.main(argv + ["--terrain", "slope:3"]) == 0
    up = json.loads(capsys.readouterr().out)
    assert cli.main(argv) == 0
    flat = json.loads(capsys.readouterr().out)
    assert up["terrain"] == "slope:3" and flat["terrain"] == "flat"
    assert up["points"][0]["speed"] != flat["points"][0]["speed"]


def test_impact_friction_ratio_is_the_impulses_of_the_impacts(biped, table2):
    """max_impact_friction_ratio from the impulses that eq. (5) applied,
    recovered independently from each impact's jump of momentum:
    M (v+ - v-) = A^T Lambda over the impact's rows (least squares)."""
    from walktune.model.symbolic import CONSTRAINTS

    res = wt.simulate(biped, table2, wt.initial_state("fig4", biped), duration=3.0, actuation="ideal")
    t, q, qd = res.t, res.q, res.qdot
    best = math.nan
    for i in np.flatnonzero(t[1:] == t[:-1]):
        event = next((e for e in res.events if e.t == t[i]), None)  # (a breakpoint repeats a sample too)
        if event is None or event.kind not in ("strike", "touchdown", "knee_stop"):
            continue
        names = {c for k, c in enumerate(CONSTRAINTS) if res.active[i] >> k & 1} | set(event.detail.split(","))
        rows = sorted([CONSTRAINTS.index(n) for n in names if n in CONSTRAINTS[:4]]
                      + [4 + CONSTRAINTS.index(n) for n in names if n in CONSTRAINTS[:4]]
                      + [8 + CONSTRAINTS.index(n) - 4 for n in names if n.startswith("knee")])
        A, _ = biped.constraint_rows(q[i], qd[i])
        dp = biped.mass_matrix(q[i]) @ (qd[i + 1] - qd[i])
        lam, *_ = np.linalg.lstsq(A[rows].T, dp, rcond=None)
        got = dict(zip(rows, lam))
        for foot in (0, 1):
            pn = sum(got.get(2 * foot + k, 0.0) for k in (0, 1))
            pt = sum(got.get(4 + 2 * foot + k, 0.0) for k in (0, 1))
            if pn >= 0.01:
                best = abs(pt) / pn if math.isnan(best) else max(best, abs(pt) / pn)
    assert best > 0 and res.metrics.max_impact_friction_ratio == pytest.approx(best, rel=1e-6)


def test_a_friction_coefficient_must_be_positive(biped, table2):
    """(a finite one is simulated with slip: tests/test_friction.py)"""
    q0 = wt.initial_state("fig4", biped)
    for bad, words in ((0.0, "expected a friction coefficient > 0"), (-1.0, "> 0")):
        with pytest.raises(ValueError, match=words):
            wt.simulate(biped, table2, q0, duration=0.5, friction=bad)
    res = wt.simulate(biped, table2, q0, duration=0.5, actuation="ideal", friction=math.inf)
    assert res.t_end == pytest.approx(0.5)
