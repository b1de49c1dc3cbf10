"""Figures: stroboscopic stick figures (the paper's Figs. 4-6), time series
(Figs. 7-8) and phase portraits (Fig. 9), written as small PNG files.

matplotlib is imported inside the functions and used through its
object-oriented API with the Agg canvas: no pyplot state, no global backend
switch, no window. Files are written atomically.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from walktune.config import atomic_write

__all__ = ["stick_figure", "time_series", "phase_portrait", "frame_indices", "run_time_series"]

RIGHT_COLOUR = "tab:red"
LEFT_COLOUR = "tab:blue"
TORSO_COLOUR = "black"
_LEG_CHAINS = {side: (f"knee_{side}", f"ankle_{side}", f"heel_{side}", f"toe_{side}", f"ankle_{side}")
               for side in ("r", "l")}


class HasPoints(Protocol):
    def points(self, q: np.ndarray) -> Mapping[str, np.ndarray]: ...


def _figure(figsize: tuple[float, float]):
    # deferred: matplotlib takes ~0.9 s to import; it loads only when a figure is drawn (module docstring)
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=100)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Any, path: str | os.PathLike, dpi: int) -> Path:
    fig.tight_layout()
    with atomic_write(path, "wb") as handle:
        fig.savefig(handle, format="png", dpi=dpi)
    return Path(path)


def frame_indices(t: np.ndarray, every: float) -> np.ndarray:
    """Indices of the samples nearest after t[0], t[0] + every, ... <= t[-1].

    t: (N,) increasing sample times, s; every: s, > 0. Returns unique
    increasing indices (the first and last frame included).
    """
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError("frame_indices: t must be a non-empty 1-D array")
    if not every > 0:
        raise ValueError(f"frame_indices: every must be > 0, got {every!r}")
    span = t[-1] - t[0]
    wanted = t[0] + every * np.arange(int(math.floor(span / every + 1e-9)) + 1)
    idx = np.minimum(np.searchsorted(t, wanted - 1e-12), t.size - 1)
    return np.unique(idx)


def stick_figure(
    biped: HasPoints,
    t: np.ndarray,
    q: np.ndarray,
    path: str | os.PathLike,
    every: float = 0.1,
    title: str | None = None,
    slope: float = 0.0,
    terrain: Any = None,
) -> Path:
    """A stroboscopic stick figure of a walk, like the paper's Fig. 4.

    biped: anything with `points(q)` -> {name: (2,) position, m} (keys hip,
    knee_r, ankle_r, toe_r, heel_r, the same with _l, torso_top);
    t: (N,) s; q: (N, 9) in model.md's order; every: time between frames, s;
    slope: ground angle, rad (positive uphill along +x); terrain: a
    `walktune.ground.Terrain` drawn as its profile h(x) (then slope is
    ignored), or None. Frames are drawn
    where the biped was (in world coordinates), older frames lighter; the
    right leg red, the left blue, the torso black. Returns the PNG's path.
    """
    # deferred: matplotlib takes ~0.9 s to import; it loads only when a figure is drawn (module docstring)
    from matplotlib.collections import LineCollection

    q = np.asarray(q, dtype=float)
    t = np.asarray(t, dtype=float)
    if q.ndim != 2 or q.shape[1] != 9 or q.shape[0] != t.shape[0]:
        raise ValueError(f"stick_figure: q must be (N, 9) with N = len(t); got {q.shape} and {t.shape}")
    idx = frame_indices(t, every)
    fig = _figure((10, 3))
    ax = fig.add_subplot()
    xs: list[float] = []
    n = len(idx)
    for rank, i in enumerate(idx):
        pts = {k: np.asarray(v, dtype=float) for k, v in biped.points(q[i]).items()}
        alpha = 0.25 + 0.75 * (rank + 1) / n
        for side, colour in (("l", LEFT_COLOUR), ("r", RIGHT_COLOUR)):
            chain = [pts["hip"]] + [pts[k] for k in _LEG_CHAINS[side]]
            ax.add_collection(LineCollection([np.array(chain)], colors=colour, linewidths=1.0, alpha=alpha))
        ax.add_collection(LineCollection([np.array([pts["hip"], pts["torso_top"]])],
                                         colors=TORSO_COLOUR, linewidths=1.5, alpha=alpha))
        xs.extend(p[0] for p in pts.values())
    ax.update_datalim([(min(xs), math.tan(slope) * min(xs)), (max(xs), math.tan(slope) * max(xs))])
    ax.autoscale_view()
    ax.margins(0.02)
    if terrain is not None and terrain.kind != "flat":
        x0, x1 = min(xs) - 0.2, max(xs) + 0.2
        gx = np.linspace(x0, x1, int((x1 - x0) / 0.002) + 2)  # 2 mm: the steps' 5 mm ramps show
        ax.plot(gx, terrain.height(gx), color="0.3", linewidth=1.0)  # the ground
    else:
        ax.axline((0.0, 0.0), slope=math.tan(slope), color="0.3", linewidth=1.0)  # the ground
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"t = {t[0]:.1f} .. {t[-1]:.1f} s, a frame every {every:g} s", fontsize=9)
    return _save(fig, path, dpi=100)


def time_series(
    path: str | os.PathLike,
    series: Mapping[str, tuple[np.ndarray, np.ndarray]],
    ylabel: str,
    title: str | None = None,
    xlabel: str = "t (s)",
) -> Path:
    """Curves y(t) on one axis (e.g. forward speed, Fig. 7; torso angle, Fig. 8).

    series: {label: (t (N,), y (N,))}; ylabel, xlabel with units. Returns the path.
    """
    return _curves(path, series, (7, 3), xlabel, ylabel, title)


#: (joint, i, j, offset): the right leg's joint angle q[i] - q[j] + offset (rad), as Fig. 9 (the left: i, j + 3)
_JOINTS = (("hip", 3, 2, 0.0), ("knee", 4, 3, 0.0), ("ankle", 5, 4, math.pi / 2))


def run_time_series(
    path: str | os.PathLike,
    *,
    t: np.ndarray,
    q: np.ndarray,
    qdot: np.ndarray,
    u: np.ndarray,
    forces: np.ndarray | None,
    title: str | None = None,
) -> Path:
    """One run against time, as the paper's Figs. 7-8 and more, in four stacked panels:
    the forward speed of the torso CoM (m/s); the torso angle th and the six
    relative joint angles (deg; hip th1 - th, knee th2 - th1, ankle
    th3 - th2 + 90 as Fig. 9, the left leg's alike); the joint torques u of eq. (15) (N m); the
    ground's normal force on each contact point (N; eq. (7)'s multipliers,
    `RolloutResult.forces`). Right leg red, left leg blue (solid: hip /
    toe, dashed: knee / heel, dotted: ankle).

    t: (N,) s; q, qdot: (N, 9) in model.md's order; u: (N, 6)
    [hip_r, knee_r, ankle_r, hip_l, knee_l, ankle_l]; forces: (N, 10) in
    ROWS order, or None (the panel says so). Returns the PNG's path.
    """
    t, q, qdot, u = (np.asarray(a, dtype=float) for a in (t, q, qdot, u))
    fig = _figure((8, 9))
    axes = fig.subplots(4, 1, sharex=True)
    axes[0].plot(t, qdot[:, 0], color=TORSO_COLOUR, linewidth=0.8)
    axes[0].set_ylabel("forward speed (m/s)")
    axes[1].plot(t, np.degrees(q[:, 2]) - 90.0, color=TORSO_COLOUR, linewidth=0.8, label="torso th - 90")
    styles = ("-", "--", ":")
    for side, colour, shift in (("r", RIGHT_COLOUR, 0), ("l", LEFT_COLOUR, 3)):
        for k, ((joint, i, j, offset), style) in enumerate(zip(_JOINTS, styles)):
            parent = q[:, 2] if j == 2 else q[:, j + shift]    # the hip's parent is the torso, for both legs
            axes[1].plot(t, np.degrees(q[:, i + shift] - parent + offset), color=colour, linestyle=style,
                         linewidth=0.8, label=f"{joint}_{side}")
            axes[2].plot(t, u[:, shift + k], color=colour, linestyle=style, linewidth=0.8, label=f"{joint}_{side}")
    axes[1].set_ylabel("angle (deg)")
    axes[2].set_ylabel("joint torque u (N m)")
    if forces is None:
        axes[3].text(0.5, 0.5, "no contact forces recorded", transform=axes[3].transAxes, ha="center")
    else:
        f = np.asarray(forces, dtype=float)
        for k, (point, colour, style) in enumerate((("toe_r", RIGHT_COLOUR, "-"), ("heel_r", RIGHT_COLOUR, "--"),
                                                   ("toe_l", LEFT_COLOUR, "-"), ("heel_l", LEFT_COLOUR, "--"))):
            axes[3].plot(t, f[:, k], color=colour, linestyle=style, linewidth=0.8, label=point)
        axes[3].legend(fontsize=7, ncol=4, loc="upper right")
    axes[3].set_ylabel("normal force (N)")
    axes[3].set_xlabel("t (s)")
    axes[1].legend(fontsize=7, ncol=4, loc="upper right")
    axes[2].legend(fontsize=7, ncol=3, loc="upper right")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    if title:
        axes[0].set_title(title, fontsize=9)
    return _save(fig, path, dpi=100)


def phase_portrait(
    path: str | os.PathLike,
    curves: Mapping[str, tuple[np.ndarray, np.ndarray]],
    xlabel: str,
    ylabel: str,
    title: str | None = None,
) -> Path:
    """Phase-plane curves (x, xdot), like Fig. 9's joint limit cycles.

    curves: {label: (x (N,), xdot (N,))}; labels with units. Returns the path.
    """
    return _curves(path, curves, (4.5, 4), xlabel, ylabel, title)


def _curves(path, curves: Mapping[str, tuple[np.ndarray, np.ndarray]], size: tuple[float, float], xlabel: str,
            ylabel: str, title: str | None) -> Path:
    """Labelled curves {label: (x (N,), y (N,))} on one axis, saved to path."""
    fig = _figure(size)
    ax = fig.add_subplot()
    for label, (x, y) in curves.items():
        ax.plot(np.asarray(x, dtype=float), np.asarray(y, dtype=float), label=label, linewidth=1.0)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=9)
    if curves:
        ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return _save(fig, path, dpi=100)
