"""walktune.plots with a stand-in biped (only `points(q)` is needed)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from walktune import plots


class FakeBiped:
    """model.md's point formulas with round segment lengths (m)."""

    l1, l2, l3, a, b, h = 0.5, 0.44, 0.44, 0.2, 0.07, 0.07

    def points(self, q):
        e = lambda ang: np.array([math.cos(ang), math.sin(ang)])  # noqa: E731
        rot = lambda ang, v: np.array([[math.cos(ang), -math.sin(ang)], [math.sin(ang), math.cos(ang)]]) @ v  # noqa: E731
        hip = np.array(q[:2]) - 0.626 * self.l1 * e(q[2])
        out = {"hip": hip, "torso_top": hip + self.l1 * e(q[2]), "com": np.array(q[:2])}
        for side, (t1, t2, t3) in (("r", q[3:6]), ("l", q[6:9])):
            knee = hip - self.l2 * e(t1)
            ankle = knee - self.l3 * e(t2)
            out.update({f"knee_{side}": knee, f"ankle_{side}": ankle,
                        f"toe_{side}": ankle + rot(t3, np.array([self.a, -self.h])),
                        f"heel_{side}": ankle + rot(t3, np.array([-self.b, -self.h]))})
        return out


def walk(n=201, duration=2.0):
    t = np.linspace(0.0, duration, n)
    q0 = np.array([0, 1.0, 1.57, 1.82, 1.78, 0.2, 1.31, 1.04, -0.35])
    q = np.tile(q0, (n, 1))
    q[:, 0] = 0.8 * t  # walks forward at 0.8 m/s
    q[:, 3] += 0.3 * np.sin(2 * np.pi * t)
    q[:, 6] -= 0.3 * np.sin(2 * np.pi * t)
    return t, q


def read_png(path):
    from matplotlib.image import imread

    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return imread(path)


def test_frame_indices():
    t = np.linspace(0.0, 1.0, 1001)
    idx = plots.frame_indices(t, 0.1)
    np.testing.assert_allclose(t[idx], np.arange(11) * 0.1, atol=1e-12)
    assert list(plots.frame_indices(np.array([0.0, 0.05, 0.3]), 0.1)) == [0, 2]  # nearest sample after each time
    with pytest.raises(ValueError):
        plots.frame_indices(t, 0.0)


def test_stick_figure_writes_a_small_png_with_both_legs(tmp_path):
    t, q = walk()
    path = plots.stick_figure(FakeBiped(), t, q, tmp_path / "out" / "stick.png", every=0.25, title="test")
    image = read_png(path)
    assert image.shape[:2] == (300, 1000)  # figsize (10, 3) at 100 dpi
    rgb = image[..., :3]
    red = (rgb[..., 0] > 0.6) & (rgb[..., 1] < 0.45) & (rgb[..., 2] < 0.45)
    blue = (rgb[..., 2] > 0.5) & (rgb[..., 0] < 0.4)
    assert red.sum() > 50 and blue.sum() > 50  # right and left legs drawn
    assert path.stat().st_size < 200_000
    assert [p.name for p in path.parent.iterdir()] == ["stick.png"]  # nothing else left behind


def test_stick_figure_checks_shapes(tmp_path):
    t, q = walk()
    with pytest.raises(ValueError, match=r"q must be \(N, 9\)"):
        plots.stick_figure(FakeBiped(), t, q[:, :8], tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_time_series_and_phase_portrait(tmp_path):
    t = np.linspace(0, 10, 500)
    ts = plots.time_series(tmp_path / "v.png", {"fast": (t, 0.9 + 0.1 * np.sin(t)), "slow": (t, 0.7 + 0 * t)},
                           ylabel="forward speed (m/s)", title="Fig. 7")
    pp = plots.phase_portrait(tmp_path / "p.png", {"hip": (np.sin(t), np.cos(t))},
                              xlabel="hip angle (rad)", ylabel="hip rate (rad/s)")
    for path in (ts, pp):
        image = read_png(path)
        assert image[..., :3].std() > 0.01  # not a blank canvas
