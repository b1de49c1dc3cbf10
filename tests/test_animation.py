"""`walktune animate` and `simulate --animate`: the GIF's frames, timing,
size and content; MP4 without ffmpeg; bad input."""
from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from walktune import cli
from walktune.config import repo_configs_dir
from walktune.plots import LEFT_COLOUR, RIGHT_COLOUR

TABLE2 = str(repo_configs_dir() / "gains" / "table2.yaml")


def run_main(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _frames(path):
    with Image.open(path) as im:
        frames, delays = [], []
        for k in range(im.n_frames):
            im.seek(k)
            delays.append(im.info["duration"])
            frames.append(np.asarray(im.convert("RGB"), dtype=int))
    return frames, delays


def _near(frame, colour, tol=40):
    from matplotlib.colors import to_rgb

    rgb = np.array(to_rgb(colour)) * 255
    return np.abs(frame - rgb).max(axis=2) < tol


def test_a_one_second_gif_has_real_time_frames_and_stays_small(capsys, tmp_path):
    out = tmp_path / "gait.gif"
    code, stdout, err = run_main(capsys, "animate", "--gains", TABLE2, "--initial", "fig4", "--actuation", "ideal",
                                 "--duration", "1", "--push", "0.3:0.2:200", "--out", str(out))
    assert code == 0, err
    frames, delays = _frames(out)
    assert len(frames) == 21  # t = 0, 0.05, ..., 1.00 s at 20 fps
    assert set(delays) == {50}  # ms: 21 frames play in 1.05 s, real time
    assert frames[0].shape == (250, 400, 3)
    assert 10_000 < out.stat().st_size < 200_000  # 5 s would stay well under the README's 1 MB
    assert "21 frames at 20 fps" in stdout and "walking" in stdout
    assert not list(tmp_path.glob(".*partial*"))
    for frame in (frames[0], frames[-1]):
        red, blue = _near(frame, RIGHT_COLOUR), _near(frame, LEFT_COLOUR)
        assert red.sum() > 100 and blue.sum() > 100  # both legs drawn in the figures' colours
        cols = np.nonzero(red | blue)[1]
        assert 100 < cols.mean() < 300  # the view follows the walker: the legs stay mid-frame
    green = [_near(f, "tab:green").sum() for f in frames]
    assert max(green[7:10]) > 50 and max(green[:5]) == 0 and max(green[12:]) == 0  # the push's arrow, 0.3-0.5 s
    assert np.abs(frames[0] - frames[-1]).sum() > 0


def test_held_points_are_filled_and_free_ones_hollow(tmp_path, biped):
    """Frame 0 with only the left toe held, frame 1 with only the left heel:
    the filled marker sits at the held point only."""
    import walktune as wt
    from walktune.animation import render_animation

    q = np.asarray(wt.initial_state("fig4"), dtype=float)
    t = np.array([0.0, 0.05])
    render_animation(biped=biped, t=t, q=np.array([q, q]), active=np.array([1 << 2, 1 << 3]),
                     path=tmp_path / "a.gif", fps=20)
    frames, _ = _frames(tmp_path / "a.gif")
    pts = biped.points(q)
    # pixel of a point: the view is 1.8 m high over 250 px, centred on the hip in x
    scale = 250 / 1.8

    def pixel(name):
        x, y = pts[name]
        return int(round(125 - (y - 0.78) * scale)), int(round(200 + (x - pts["hip"][0]) * scale))

    def filled(frame, name):
        r, c = pixel(name)
        return _near(frame, LEFT_COLOUR)[r - 1:r + 2, c - 1:c + 2].all()

    assert filled(frames[0], "toe_l") and not filled(frames[0], "heel_l")
    assert filled(frames[1], "heel_l") and not filled(frames[1], "toe_l")


def test_simulate_animate_writes_the_same_kind_of_file(capsys, tmp_path):
    out = tmp_path / "walk.gif"
    code, stdout, err = run_main(capsys, "simulate", "--gains", TABLE2, "--duration", "0.5", "--actuation", "ideal",
                                 "--animate", str(out), "--fps", "10")
    assert code == 0, err
    frames, delays = _frames(out)
    assert len(frames) == 6 and set(delays) == {100}
    assert stdout.startswith("status") and f"wrote {out}" in stdout


@pytest.mark.parametrize("command", ["animate", "simulate"])
def test_size_sets_the_frame_and_the_drawing_scales_with_it(capsys, tmp_path, command):
    out = tmp_path / "big.gif"
    where = ["--out", str(out)] if command == "animate" else ["--animate", str(out), "--fps", "10"]
    code, stdout, err = run_main(capsys, command, "--gains", TABLE2, "--duration", "0.2", "--actuation", "ideal",
                                 "--size", "800x500", *where)
    assert code == 0, err
    frames, _ = _frames(out)
    assert frames[0].shape == (500, 800, 3) and "at 20 fps, 800x500," in stdout or "at 10 fps, 800x500," in stdout
    small = tmp_path / "small.gif"
    assert run_main(capsys, "animate", "--gains", TABLE2, "--duration", "0.2", "--actuation", "ideal",
                    "--out", str(small))[0] == 0
    default, _ = _frames(small)
    assert default[0].shape == (250, 400, 3)
    for colour in (RIGHT_COLOUR, LEFT_COLOUR):   # twice the height: about four times the pixels of each leg
        ratio = _near(frames[0], colour).sum() / _near(default[0], colour).sum()
        assert 3 < ratio < 5, ratio


def test_mp4_without_ffmpeg_is_one_line_and_exit_2(capsys, tmp_path, monkeypatch):
    import matplotlib

    monkeypatch.setitem(matplotlib.rcParams, "animation.ffmpeg_path", str(tmp_path / "no-ffmpeg-here"))
    code, _, err = run_main(capsys, "animate", "--duration", "1", "--out", str(tmp_path / "gait.mp4"))
    assert code == 2 and err.count("\n") == 1
    assert "MP4 needs ffmpeg" in err and "apt-get install ffmpeg" in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("argv, message", [
    (("--out", "gait.avi"), "expected a .gif or .mp4 file"),
    (("--out", "gait.gif", "--fps", "15"), "divides 100"),
    (("--out", "gait.gif", "--fps", "0"), "expected a whole number >= 1"),
    (("--out", "gait.gif", "--duration", "-1"), "expected a number > 0"),
    (("--out", "gait.gif", "--initial", "fig9"), "unknown initial state"),
    ((), "the following arguments are required: --out"),
    (("--out", "gait.gif", "--size", "800"), "argument --size: expected WIDTHxHEIGHT in pixels such as 800x500"),
    (("--out", "gait.gif", "--size", "32x32"), "argument --size: expected each side from 64 to 4096 pixels"),
    (("--out", "gait.gif", "--size=-8x100"), "argument --size: expected WIDTHxHEIGHT"),
])
def test_animate_bad_input(capsys, tmp_path, monkeypatch, argv, message):
    monkeypatch.chdir(tmp_path)
    code, _, err = run_main(capsys, "animate", *argv)
    assert code == 2 and err.count("\n") == 1 and message in err, err
    assert not list(tmp_path.iterdir())


def test_an_mp4_needs_even_sides(capsys, tmp_path):
    # checked before ffmpeg is looked for: the same line with or without it
    code, _, err = run_main(capsys, "animate", "--size", "801x500", "--out", str(tmp_path / "gait.mp4"))
    assert code == 2 and err.count("\n") == 1 and "--size 801x500: an MP4 frame needs an even width and height" in err
    assert not list(tmp_path.iterdir())


def test_simulate_animate_bad_suffix_fails_before_simulating(capsys, tmp_path):
    code, out, err = run_main(capsys, "simulate", "--animate", str(tmp_path / "walk.png"))
    assert code == 2 and "--animate" in err and ".gif or .mp4" in err and out == ""
