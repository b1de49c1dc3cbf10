"""The gait as an animation: a stick figure that walks, as a GIF or an MP4.

Each frame draws the biped at one instant in the colours of the project's
figures (`walktune.plots`: right leg red, left leg blue, torso black), the
ground line with a tick every 0.25 m (so that the ground moves past when the
view follows the walker), the toe and heel points filled when held on the
ground (hollow when free), a locked knee as a ring, a push as an arrow on the
torso's centre of mass with its force, and a counter: time, s, and forward
speed of the torso's centre of mass averaged over the last second, m/s.

The view follows the hip. Playback is real time: frame k shows the walk at
t0 + k / fps and is shown for 1 / fps s. GIFs go through Pillow
(matplotlib's PillowWriter; no system dependency); GIF frame delays are
whole hundredths of a second, so a GIF's fps must divide 100. MP4 needs
ffmpeg on PATH (`ffmpeg_available`). matplotlib's object-oriented API on the
Agg canvas, no pyplot; the file is written to a temporary name and renamed.
"""
from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from walktune.config.atomic import check_writable, is_no_room, no_room, write_error
from walktune.errors import ConfigError
from walktune.plots import LEFT_COLOUR, RIGHT_COLOUR, TORSO_COLOUR

__all__ = ["render_animation", "frame_times", "ffmpeg_available", "check_animation_path", "FORMATS",
           "DEFAULT_FPS", "DEFAULT_SIZE", "MEAN_SPEED_WINDOW"]

#: Output formats by file suffix.
FORMATS = (".gif", ".mp4")
#: Frames per second (divides 100: exact GIF delays, real-time playback).
DEFAULT_FPS = 20
#: Frame size, pixels (width, height).
DEFAULT_SIZE = (400, 250)
#: The speed counter averages over this much of the past, s.
MEAN_SPEED_WINDOW = 1.0
#: The view's height, m (its width follows from the frame's aspect, centred on the hip).
_Y_RANGE = (-0.12, 1.68)
#: Arrow length per newton of push, m/N (200 N -> 0.4 m).
_ARROW_PER_N = 0.002
_POINT_BITS = {"toe_r": 0, "heel_r": 1, "toe_l": 2, "heel_l": 3}
_KNEE_BITS = {"knee_r": 4, "knee_l": 5}
_SIDES = (("l", LEFT_COLOUR), ("r", RIGHT_COLOUR))  # left first: the right leg is drawn in front
_DPI = 100


class HasPoints(Protocol):
    def points(self, q: np.ndarray) -> Mapping[str, np.ndarray]: ...


class _Push(Protocol):
    @property
    def t_start(self) -> float: ...
    @property
    def duration(self) -> float: ...
    @property
    def fx(self) -> float: ...
    @property
    def fy(self) -> float: ...


def ffmpeg_available() -> bool:
    """True when matplotlib finds ffmpeg (rcParams['animation.ffmpeg_path'], default: on PATH)."""
    # deferred: matplotlib takes ~0.9 s to import; `walktune animate` checks its arguments first
    from matplotlib import animation

    return animation.writers.is_available("ffmpeg")


def check_animation_path(path: str | os.PathLike, *, fps: int = DEFAULT_FPS, option: str = "--out",
                         size: tuple[int, int] = DEFAULT_SIZE) -> Path:
    """The output file of an animation, checked before any simulation:
    suffix .gif or .mp4, ffmpeg present for .mp4, a GIF fps that divides 100,
    an MP4 frame of even sides (H.264's 4:2:0 chroma), a writable folder.
    Raises a one-line ConfigError naming `option`."""
    out = Path(path)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise ConfigError(f"{option} {os.fspath(path)}: expected a .gif or .mp4 file")
    if suffix == ".mp4" and (size[0] % 2 or size[1] % 2):
        raise ConfigError(f"--size {size[0]}x{size[1]}: an MP4 frame needs an even width and height")
    if not (isinstance(fps, int) and 1 <= fps <= 100):
        raise ConfigError(f"--fps {fps}: expected a whole number of frames per second from 1 to 100")
    if suffix == ".gif" and 100 % fps:
        raise ConfigError(f"--fps {fps}: a GIF stores frame delays in 1/100 s, so real-time playback needs an fps"
                          " that divides 100 (10, 20, 25, 50)")
    if suffix == ".mp4" and not ffmpeg_available():
        raise ConfigError(f"{option} {os.fspath(path)}: MP4 needs ffmpeg, which is not on PATH; install it"
                          " (e.g. apt-get install ffmpeg) or write a .gif (no system dependency)")
    if out.is_dir():
        raise ConfigError(f"{option} {os.fspath(path)}: is a directory; give a file name ending in .gif or .mp4")
    return check_writable(path, option=option)


def frame_times(t: np.ndarray, fps: int) -> np.ndarray:
    """The instants of the frames, s: t[0], t[0] + 1/fps, ... <= t[-1]
    (t: (N,) increasing sample times, s)."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size == 0:
        raise ValueError("frame_times: t must be a non-empty 1-D array")
    n = int(math.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    return t[0] + np.arange(n) / fps


def _sample(t: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Index of the last sample at or before each time."""
    return np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, t.size - 1)


def _mean_speed(t: np.ndarray, x: np.ndarray, i: int) -> float:
    """Forward speed of the torso CoM over the last MEAN_SPEED_WINDOW s up to sample i, m/s."""
    j = int(np.searchsorted(t, t[i] - MEAN_SPEED_WINDOW))
    return float((x[i] - x[j]) / (t[i] - t[j])) if t[i] > t[j] else math.nan


def render_animation(
    *,
    biped: HasPoints,
    t: np.ndarray,
    q: np.ndarray,
    active: np.ndarray,
    path: str | os.PathLike,
    fps: int = DEFAULT_FPS,
    pushes: Sequence[_Push] = (),
    slope: float = 0.0,
    title: str = "",
    size: tuple[int, int] = DEFAULT_SIZE,
    terrain=None,
) -> Path:
    """Write the walk (t, q) as an animation to `path` (.gif or .mp4; see
    `check_animation_path`); returns the path.

    biped: anything with points(q) -> {name: (2,) m} (torso CoM `com`, hip,
    torso_top, knee/ankle/toe/heel _r/_l); t: (N,) s; q: (N, 9) in model.md's
    order (m, rad); active: (N,) bit masks of the held constraints (bit 0
    toe_r, 1 heel_r, 2 toe_l, 3 heel_l, 4 knee_r, 5 knee_l); pushes: objects
    with t_start, duration (s), fx, fy (N); slope: ground angle, rad;
    terrain: a `walktune.ground.Terrain` (drawn as its profile h(x); then
    slope is ignored) or None; title:
    a line above the counter; size: (width, height) pixels. The drawing
    scales with the height (lines and text keep their proportions; a wider
    frame shows more ground).
    """
    # deferred: matplotlib takes ~0.9 s to import; `walktune animate` checks its arguments first
    from matplotlib import animation
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    out = check_animation_path(path, fps=fps, size=size)
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    active = np.asarray(active, dtype=np.int64)
    if q.ndim != 2 or q.shape[1] != 9 or q.shape[0] != t.shape[0] or active.shape != t.shape:
        raise ValueError(f"render_animation: t (N,), q (N, 9), active (N,) expected; got {t.shape}, {q.shape},"
                         f" {active.shape}")
    times = frame_times(t, fps)
    idx = _sample(t, times)

    dpi = _DPI * size[1] / DEFAULT_SIZE[1]  # points scale with the frame's height
    fig = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_axis_off()
    ax.set_ylim(*_Y_RANGE)
    half_width = 0.5 * (_Y_RANGE[1] - _Y_RANGE[0]) * size[0] / size[1]  # equal scales on x and y
    x_lo, x_hi = float(q[:, 0].min()) - 3.0, float(q[:, 0].max()) + 3.0
    ticks = np.arange(math.floor(x_lo / 0.25) * 0.25, x_hi, 0.25)
    if terrain is not None and terrain.kind != "flat":
        xs = np.linspace(x_lo, x_hi, int((x_hi - x_lo) / 0.002) + 2)  # 2 mm: the steps' 5 mm ramps show
        ax.plot(xs, terrain.height(xs), color="0.35", linewidth=1.2)  # the ground
        ground = terrain.height(ticks)
    else:
        grade = math.tan(slope)
        ax.axline((0.0, 0.0), slope=grade, color="0.35", linewidth=1.2)  # the ground
        ground = grade * ticks
    ax.vlines(ticks, ground - 0.06, ground, colors="0.6", linewidth=0.8)
    legs = {side: ax.plot([], [], color=c, linewidth=2.2, solid_capstyle="round")[0] for side, c in _SIDES}
    torso = ax.plot([], [], color=TORSO_COLOUR, linewidth=3.0, solid_capstyle="round")[0]
    feet = {name: ax.plot([], [], marker="o", markersize=5, markeredgewidth=1.2, linestyle="none",
                          color=RIGHT_COLOUR if name.endswith("_r") else LEFT_COLOUR)[0] for name in _POINT_BITS}
    knees = {name: ax.plot([], [], marker="o", markersize=7, markerfacecolor="none", markeredgewidth=1.2,
                           linestyle="none", color=RIGHT_COLOUR if name.endswith("_r") else LEFT_COLOUR)[0]
             for name in _KNEE_BITS}
    counter = ax.text(0.02, 0.97, "", transform=ax.transAxes, ha="left", va="top", fontsize=8, family="monospace")
    arrows: list[Any] = []

    writer_cls = animation.PillowWriter if out.suffix.lower() == ".gif" else animation.FFMpegWriter
    writer = writer_cls(fps=fps)
    tmp = out.with_name(f".{out.stem}.partial{out.suffix}")

    with no_room(out):
        out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with writer.saving(fig, os.fspath(tmp), dpi=dpi):
            for time, i in zip(times, idx):
                pts = biped.points(q[i])
                hip_x = float(pts["hip"][0])
                ax.set_xlim(hip_x - half_width, hip_x + half_width)
                for side, _ in _SIDES:
                    chain = np.array([pts["hip"], pts[f"knee_{side}"], pts[f"ankle_{side}"], pts[f"heel_{side}"],
                                      pts[f"toe_{side}"], pts[f"ankle_{side}"]])
                    legs[side].set_data(chain[:, 0], chain[:, 1])
                torso.set_data([pts["hip"][0], pts["torso_top"][0]], [pts["hip"][1], pts["torso_top"][1]])
                for name, bit in _POINT_BITS.items():
                    held = bool(active[i] >> bit & 1)
                    feet[name].set_data([pts[name][0]], [pts[name][1]])
                    feet[name].set_markerfacecolor(feet[name].get_color() if held else "white")
                for name, bit in _KNEE_BITS.items():
                    knees[name].set_data([pts[name][0]], [pts[name][1]])
                    knees[name].set_visible(bool(active[i] >> bit & 1))
                for a in arrows:
                    a.remove()
                arrows.clear()
                for p in pushes:
                    if p.t_start <= time < p.t_start + p.duration:
                        com = np.asarray(pts["com"], dtype=float)
                        start = com - _ARROW_PER_N * np.array([p.fx, p.fy])  # the arrow ends on the CoM
                        arrows.append(ax.annotate("", xy=com, xytext=start,
                                                  arrowprops={"arrowstyle": "-|>", "color": "tab:green", "lw": 2}))
                        arrows.append(ax.text(start[0], start[1] + 0.06, f"{math.hypot(p.fx, p.fy):.0f} N",
                                              color="tab:green", fontsize=8, ha="center"))
                speed = _mean_speed(t, q[:, 0], int(i))
                speed_text = f"{speed:.2f} m/s" if math.isfinite(speed) else "- m/s"
                counter.set_text((title + "\n" if title else "") + f"t {time:5.2f} s  speed {speed_text}")
                writer.grab_frame()
        os.replace(tmp, out)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if is_no_room(exc):  # a full disk: one line naming the file, nothing half-written
            raise write_error(out, exc) from None
        raise
    return out
