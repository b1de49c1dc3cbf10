"""The model (Section II-A, Table I, model.md): M, h + G, points, E."""
import json
from pathlib import Path

import numpy as np
import pytest

import walktune as wt

REF = Path(__file__).resolve().parent / "data" / "reference_states.json"  # origin: tests/data/README.md


def _states(n=6, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = np.r_[rng.normal(0, 0.3, 2) + [0, 1.2], rng.uniform(0.5, 2.6, 7)]
        yield q, rng.normal(0, 1.5, 9)


def test_mass_matrix_symmetric_positive_definite(biped):
    for q, _ in _states(20):
        M = biped.mass_matrix(q)
        assert np.allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 1e-4
        assert M[0, 0] == pytest.approx(75.0) and M[1, 1] == pytest.approx(75.0)


def test_against_independent_rigid_body_library(biped):
    ref = json.loads(REF.read_text())
    assert np.allclose(biped.E, np.array(ref["E"]), atol=0)
    for name, s in ref["states"].items():
        q, qd = np.array(s["q"]), np.array(s["qdot"])
        assert np.allclose(biped.mass_matrix(q), np.array(s["mass_matrix"]), atol=1e-8), name
        assert np.allclose(biped.bias(q, qd), np.array(s["bias"]), atol=1e-8), name
        pts = biped.points(q)
        for k, v in s["points"].items():
            assert np.allclose(pts[k], v, atol=1e-9), (name, k)


def test_mass_matrix_and_bias_from_finite_differences_of_the_energies(biped):
    """Lagrange's equations evaluated numerically from T(q, qd) and V(q):
    M = d2T/dqd2, h + G = (d2T/dqd dq) qd - dT/dq + dV/dq."""
    eps = 1e-5

    def T(q, qd):
        return biped.energy(q, qd)[0]

    def V(q):
        return biped.energy(q, np.zeros(9))[1]

    eye = np.eye(9)
    for q, qd in _states(3, seed=7):
        M_fd = np.array([[(T(q, eye[i] + eye[j]) - T(q, eye[i]) - T(q, eye[j]) + T(q, 0 * eye[0])) for j in range(9)]
                         for i in range(9)])
        assert np.allclose(M_fd, biped.mass_matrix(q), atol=1e-8)
        dT_dq = np.array([(T(q + eps * eye[i], qd) - T(q - eps * eye[i], qd)) / (2 * eps) for i in range(9)])
        dV_dq = np.array([(V(q + eps * eye[i]) - V(q - eps * eye[i])) / (2 * eps) for i in range(9)])
        # d/dt (dT/dqd) - (M qdd) = (dM/dq . qd) qd: directional derivative of M qd along qd
        Mqd = lambda qq: biped.mass_matrix(qq) @ qd  # noqa: E731
        dMqd = (Mqd(q + eps * qd) - Mqd(q - eps * qd)) / (2 * eps)
        bias_fd = dMqd - dT_dq + dV_dq
        assert np.allclose(bias_fd, biped.bias(q, qd), atol=1e-5)


def test_points_follow_model_md(biped):
    q = np.array([0, 1.27, 1.57, 1.82, 1.78, 0.2, 1.31, 1.04, -0.35])
    p = biped.points(q)
    P = biped.params
    l1, l2, l3 = (P.length(s) for s in (P.torso, P.thigh, P.shank))
    e = lambda a: np.array([np.cos(a), np.sin(a)])  # noqa: E731
    hip = q[:2] - 0.626 * l1 * e(q[2])
    assert np.allclose(p["hip"], hip)
    assert np.allclose(p["knee_r"], hip - l2 * e(q[3]))
    assert np.allclose(p["ankle_l"], hip - l2 * e(q[6]) - l3 * e(q[7]))
    assert np.linalg.norm(p["toe_r"] - p["heel_r"]) == pytest.approx(np.hypot(P.a + P.b, 0))


def test_initial_states_gaps_as_model_md_states(biped):
    """model.md: fig4's right heel at +3 mm and left toe at +1 mm, fig5's right
    foot at -1 mm and left foot at +13 mm, fig6's right foot at -3 mm (the
    paper's two-decimal rounding); knees flexed."""
    from walktune.config.initial_states import load_initial_states

    expect = {"fig4": {"heel_r": 3, "toe_l": 1}, "fig5": {"toe_r": -1, "heel_r": -1, "toe_l": 13, "heel_l": 13},
              "fig6": {"toe_r": -3, "heel_r": -3}}
    idx = {"toe_r": 0, "heel_r": 1, "toe_l": 2, "heel_l": 3}
    states = load_initial_states()
    for name, points in expect.items():
        gaps = biped.gaps(np.array(states[name].q))
        for c, mm in points.items():
            assert gaps[idx[c]] * 1000 == pytest.approx(mm, abs=0.6), (name, c, gaps[idx[c]])
        assert gaps[4] >= 0 and gaps[5] >= 0


def test_initial_states_settle_on_their_lowest_contact(biped):
    from walktune.config.initial_states import load_initial_states

    idx = {"toe_r": 0, "heel_r": 1, "toe_l": 2, "heel_l": 3}
    for name, spec in load_initial_states().items():
        q = wt.initial_state(name, biped)
        gaps = biped.gaps(q)
        named = [gaps[idx[c]] for c in spec.contact]
        assert min(named) == pytest.approx(0, abs=1e-12)
        assert gaps[:4].min() >= -1e-12
        assert np.allclose(q[2:], spec.q[2:]) and q[0] == pytest.approx(spec.q[0])


def test_unknown_initial_state_is_a_config_error():
    with pytest.raises(wt.ConfigError, match="fig4"):
        wt.initial_state("fig7")


def test_biped_yaml_round_trip_and_errors(tmp_path):
    b = wt.Biped.from_yaml(Path(__file__).resolve().parents[1] / "configs" / "biped.yaml")
    assert b.params == wt.BipedParams()
    bad = tmp_path / "b.yaml"
    for text, field in [("M: '75'\n", "M"), ("L: -1\n", "L"), ("segments: {torso: {mass: .nan}}\n", "torso.mass"),
                        ("foo: 1\n", "foo"), ("segments: {torso: {mass: 0.5}}\n", "sum")]:
        bad.write_text(text)
        with pytest.raises(wt.ConfigError, match=field) as err:
            wt.Biped.from_yaml(bad)
        assert str(bad) in str(err.value) and "\n" not in str(err.value)
