"""walktune.robot.headroom against what it reads: model.md's joint angles, the kernels' own limits (the
symbolic `walktune.robot.actuation.limits`, and the saturation the rollout's metrics measure from the
kernels' u_cut), and its closed-form scales against rollouts under profiles just above and just below them."""
from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import walktune as wt
from walktune.config import resolve_gains_path
from walktune.robot import load_robot, robot_from_dict
from walktune.robot.actuation import limits
from walktune.robot.headroom import headroom, joint_rates, torque_limit
from walktune.sim.metrics import window


def _limits_only(*, hip: float, knee: float, ankle: float, w0: tuple[float, float, float] | None = None):
    """human_scale's layout with only peak torques (N m) and no-load speeds (rad/s; None: no line)."""
    data = load_robot("human_scale").to_dict()
    for j, peak, speed in zip(("hip", "knee", "ankle"), (hip, knee, ankle), w0 or (None, None, None)):
        data["actuators"][j].update(peak_torque=peak, no_load_speed=speed, rotor_inertia=0.0, viscous=0.0,
                                    coulomb=0.0, motor=None)
    data["name"] = "limits_only"
    return robot_from_dict(data, "test")


def test_joint_rates_are_model_md_relative_angle_rates():
    rng = np.random.default_rng(3)
    qd = rng.normal(size=(5, 9))
    th, t1, t2, t3, t4, t5, t6 = (qd[:, i] for i in range(2, 9))
    # model.md: hip = th1 - th, knee = th2 - th1, ankle = th3 - th2 + pi/2 (left alike)
    expected = np.stack([t1 - th, t2 - t1, t3 - t2, t4 - th, t5 - t4, t6 - t5], axis=1)
    assert np.allclose(joint_rates(qd), expected, rtol=0, atol=1e-14)


def test_torque_limit_is_the_kernels_limit_in_us_direction():
    robot = load_robot("human_scale")
    ents = robot.kernel_entries()
    f = ca.Function("lim", [om := ca.SX.sym("om", 6)], list(limits(om, ca.DM(ents["u_max"]), ca.DM(ents["w_noload"]))))
    rng = np.random.default_rng(5)
    for _ in range(50):
        omega, u = rng.uniform(-20, 20, 6), rng.uniform(-200, 200, 6)
        lo, hi = (np.asarray(x).ravel() for x in f(omega))
        expected = np.where(u > 0, hi, np.where(u < 0, -lo, ents["u_max"]))
        assert np.allclose(torque_limit(u[None], omega[None], robot=robot)[0], expected, rtol=1e-14, atol=1e-12)
    assert np.all(np.isinf(torque_limit(np.ones((1, 6)), np.ones((1, 6)), robot=load_robot("paper"))))


def test_time_at_the_limit_is_the_saturation_the_kernels_cut(biped):
    robot = load_robot("human_scale")
    gains = wt.Gains.from_yaml(resolve_gains_path("robot_v0.81"))
    r = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=10.0, robot=robot)
    a, b = window(10.0)
    h = headroom(r.t, r.qdot, r.u, robot=robot, t_from=a, t_to=b)
    sat = np.array(r.metrics.saturated_fraction) * (b - a)
    assert sat[0] > 0.2 and sat[3] > 0.2  # the hips saturate (docs/robustness.md: 7-9 % of the walk)
    assert np.allclose(h.at_limit, sat, rtol=0, atol=2e-3), (h.at_limit, sat)
    assert max(h.peak[0], h.peak[3]) == pytest.approx(113.0, abs=1e-9)


@pytest.fixture(scope="module")
def paper_walk(biped):
    """v0.81's first 3 s from fig4 with torque limits that never bind (1e6 N m, no line): the paper's
    trajectory to round-off, on the kernels of a profile with limits (so that a run under binding-free
    limits gives the same numbers bit for bit)."""
    gains = wt.Gains.from_yaml(resolve_gains_path("v0.81"))
    free = _limits_only(hip=1e6, knee=1e6, ankle=1e6)
    ref = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=3.0, robot=free)
    paper = wt.simulate(biped, gains, wt.initial_state("fig4"), duration=3.0, robot="paper")
    assert ref.t.shape == paper.t.shape and np.allclose(ref.q, paper.q, rtol=0, atol=1e-9)
    return gains, ref


def _same(r, ref) -> bool:
    return r.t.shape == ref.t.shape and np.array_equal(r.q, ref.q) and np.array_equal(r.u, ref.u)


def test_peak_scale_is_where_the_paper_trajectory_starts_to_saturate(biped, paper_walk):
    gains, ref = paper_walk
    base = dict(hip=100.0, knee=60.0, ankle=150.0, w0=(8.0, 12.0, 10.0))
    h = headroom(ref.t, ref.qdot, ref.u, robot=_limits_only(**base))
    s = max(h.peak_scale)
    assert 1.0 < s < math.inf
    def run(f):
        prof = _limits_only(hip=base["hip"] * f, knee=base["knee"] * f, ankle=base["ankle"] * f, w0=base["w0"])
        return wt.simulate(biped, gains, wt.initial_state("fig4"), duration=3.0, robot=prof)
    assert _same(run(s * 1.001), ref)          # every torque within the limits: the paper's numbers
    assert not _same(run(s * 0.99), ref)       # just below: some torque is cut


def test_speed_scale_is_where_the_paper_trajectory_meets_the_line(biped, paper_walk):
    gains, ref = paper_walk
    peaks = np.abs(ref.u).max(axis=0)
    base = dict(hip=2 * max(peaks[0], peaks[3]), knee=2 * max(peaks[1], peaks[4]), ankle=2 * max(peaks[2], peaks[5]))
    w0 = (1.0, 1.0, 1.0)
    h = headroom(ref.t, ref.qdot, ref.u, robot=_limits_only(**base, w0=w0))
    assert max(h.peak_scale) > 1.0  # the line binds somewhere at these no-load speeds
    k = max(h.speed_scale)
    assert 1.0 < k < math.inf
    def run(f):
        return wt.simulate(biped, gains, wt.initial_state("fig4"), duration=3.0,
                           robot=_limits_only(**base, w0=tuple(f * w for w in w0)))
    assert _same(run(k * 1.001), ref)
    assert not _same(run(k * 0.99), ref)
    over = _limits_only(hip=0.4 * base["hip"], knee=base["knee"], ankle=base["ankle"], w0=w0)
    hips = headroom(ref.t, ref.qdot, ref.u, robot=over).speed_scale[0::3]
    assert math.isinf(max(hips))  # a hip beyond its peak torque: no no-load speed helps
