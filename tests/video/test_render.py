"""Offscreen videos: both GL backends, decoded frames, ghost poses, determinism, failures."""

import ctypes.util
import os
import subprocess
import sys

import imageio_ffmpeg
import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.sim import closed_loop, ideal
from spherebot_mj.video import encode as video
from spherebot_mj.video import overlay, palette, poses, render
from spherebot_mj.video.render import RenderError, VideoOptions

SHORT = """
name = "clip"
[initial]
position = [1.0, 0.5]
angular_velocity = [0.0, 0.0, 0.0]
[simulation]
duration = 1.5
"""


def read_video(path):
    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    frames = [np.frombuffer(f, np.uint8).reshape(h, w, 3) for f in gen]
    return meta, np.stack(frames)


def have_osmesa():
    return ctypes.util.find_library("OSMesa") is not None


@pytest.mark.parametrize("backend", ["egl", "osmesa", None])
def test_short_clip_decodes_with_the_asked_size_rate_and_motion(tmp_path, backend):
    """None: MUJOCO_GL unset on a machine with no display, as a user's headless machine is;
    the command chooses a backend, before MuJoCo is imported (it reads MUJOCO_GL once: the
    parser importing the sweeps' runner, and so MuJoCo, broke ``render`` there)."""
    if backend == "osmesa" and not have_osmesa() and not os.environ.get("CI"):
        pytest.skip("Debian's libosmesa6 is not installed (CI installs it)")
    (tmp_path / "clip.toml").write_text(SHORT)
    env = {k: v for k, v in os.environ.items()  # mujoco sets PYOPENGL_PLATFORM
           if k not in ("PYOPENGL_PLATFORM", "MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    if backend is not None:
        env["MUJOCO_GL"] = backend
    out = tmp_path / f"{backend}.mp4"
    res = subprocess.run(
        [sys.executable, "-m", "spherebot_mj.cli", "render", str(tmp_path / "clip.toml"),
         "--out", str(out), "--width", "160", "--height", "120", "--fps", "20", "--speed", "1",
         "--end", "1.0", "--poster"],
        env=env, capture_output=True, text=True, timeout=300,
    )
    assert res.returncode == 0, res.stderr[-2000:]
    meta, frames = read_video(out)
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert meta["size"] == (160, 120) and meta["fps"] == 20.0
    assert len(frames) == 21  # t = 0, 0.05, ..., 1.0 s
    assert all(f.std() > 5 for f in frames)  # not blank
    diffs = [np.abs(a.astype(int) - b).mean() for a, b in zip(frames[:-1], frames[1:])]
    assert min(diffs[5:]) > 0.01  # the ball moves: every later frame differs from the last
    assert np.abs(frames[0].astype(int) - frames[-1]).mean() > 1.0
    assert (tmp_path / f"{backend}.png").exists()
    assert backend is not None or "rendering with MUJOCO_GL=" in res.stderr


@pytest.fixture(scope="module")
def runs():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 6.0})
    return closed_loop.simulate(s), ideal.simulate(s, "paper")


def test_ghost_coincides_first_then_parts(runs, monkeypatch):
    mj, paper = runs
    seen = []
    original = render.FrameRenderer.frame

    def spy(self, p, k, *, ghost=None, label="", **kw):
        seen.append((p.t[k], p.position[k].copy(), ghost.position[k].copy(), p.quat[k].copy(),
                     ghost.quat[k].copy()))
        return original(self, p, k, ghost=ghost, label=label, **kw)

    monkeypatch.setattr(render.FrameRenderer, "frame", spy)
    opts = VideoOptions(width=96, height=64, fps=5, speed=1.0)
    frames = video.render_frames(mj, opts, ghost=paper)
    assert len(frames) == len(seen) == 31
    t0, p0, g0, q0, gq0 = seen[0]
    assert np.linalg.norm(p0[:2] - g0[:2]) < 1e-9 and abs(p0[2] - g0[2]) < 1e-3  # rest height
    assert min(np.linalg.norm(q0 - gq0), np.linalg.norm(q0 + gq0)) < 1e-9
    gaps = [np.linalg.norm(p[:2] - g[:2]) for _, p, g, _, _ in seen]
    assert max(gaps) > 0.2  # the paper model parts from MuJoCo (m r^2 is not small)
    monkeypatch.undo()
    # The ghost is drawn: frames with it differ from frames without it.
    plain = video.render_frames(mj, VideoOptions(width=96, height=64, fps=5, speed=1.0,
                                                 overlays=frozenset({"trail", "axes"})))
    assert frames.shape == plain.shape
    assert all(np.abs(a.astype(int) - b).mean() > 0.05 for a, b in zip(frames[::10], plain[::10]))


def test_rendering_a_stored_run_twice_gives_the_same_frames(runs, tmp_path):
    mj, paper = runs
    path = mj.save(tmp_path / "mj.npz")
    from spherebot_mj.sim.trajectory import Trajectory

    opts = VideoOptions(width=128, height=96, fps=4, speed=2.0)
    a = video.render_frames(Trajectory.load(path), opts, ghost=paper)
    b = video.render_frames(Trajectory.load(path), opts, ghost=paper)
    assert a.shape == (13, 96, 128, 3) and np.array_equal(a, b)


def test_frame_times_follow_fps_and_speed_not_the_physics_step(runs):
    mj, _ = runs
    t = render.frame_times(mj, VideoOptions(fps=25, speed=4.0, start=1.0, end=5.0))
    np.testing.assert_allclose(np.diff(t), 0.16)
    assert t[0] == 1.0 and t[-1] == pytest.approx(5.0)
    with pytest.raises(RenderError, match="time span"):
        render.frame_times(mj, VideoOptions(start=10.0))


def test_side_by_side_and_gif(runs, tmp_path):
    mj, paper = runs
    opts = VideoOptions(width=64, height=48, fps=4, speed=3.0)
    frames = video.render_frames(mj, opts, ghost=paper, side_by_side=True)
    assert frames.shape[1:] == (48, 128, 3)
    out = video.write_video(mj, tmp_path / "v.gif", opts, ghost=paper)
    assert out.stat().st_size > 1000 and out.read_bytes()[:3] == b"GIF"


@pytest.mark.parametrize("kw, words", [({"width": 101}, "even number"), ({"camera": "side"}, "cameras are"),
                                       ({"overlays": frozenset({"glow"})}, "overlays are"),
                                       ({"fps": 0}, "must be > 0")])
def test_bad_video_options(kw, words):
    with pytest.raises(RenderError, match=words):
        VideoOptions(**kw)


@pytest.mark.parametrize("value, words", [("glfw", "cannot create an OpenGL context"),
                                          ("bogus", "not a MuJoCo rendering backend")])
def test_no_usable_gl_backend_is_one_line_and_exit_2(tmp_path, value, words):
    (tmp_path / "clip.toml").write_text(SHORT)
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM")}
    env["MUJOCO_GL"] = value
    res = subprocess.run([sys.executable, "-m", "spherebot_mj.cli", "render",
                          str(tmp_path / "clip.toml"), "--out", str(tmp_path / "x.mp4")],
                         env=env, capture_output=True, text=True, timeout=300)
    assert res.returncode == 2, res.stderr
    assert words in res.stderr and "Traceback" not in res.stderr
    assert res.stderr.strip().count("\n") == 0
    assert "MUJOCO_GL=osmesa" in res.stderr or "not a MuJoCo" in res.stderr  # says how to fix


def test_backend_choice_when_nothing_works(monkeypatch):
    monkeypatch.delenv("MUJOCO_GL", raising=False)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(video, "_probe", lambda b: f"no {b} here")
    with pytest.raises(RenderError, match=r"tried egl: no egl here; osmesa: no osmesa here.*libosmesa6"):
        video.choose_backend(lambda _line: None)
    monkeypatch.setattr(video, "_probe", lambda b: None if b == "osmesa" else "nope")
    said = []
    assert video.choose_backend(said.append) == "osmesa" and "osmesa" in said[0]
    assert os.environ["MUJOCO_GL"] == "osmesa"
    monkeypatch.setenv("MUJOCO_GL", "egl")  # restore for the rest of this process



def test_side_by_side_panes_each_show_their_own_model_and_numbers(monkeypatch):
    """The text cache was keyed by frame only: the right pane showed the left pane's numbers."""
    s = scenario.load("paper-a").replace(**{"simulation.duration": 4.0})
    mj, paper = closed_loop.simulate(s), ideal.simulate(s, "paper")
    seen = []
    original = poses.overlay_text

    def spy(p, k, label, **kw):
        text = original(p, k, label, **kw)
        seen.append((k, label, text, kw))
        return text

    monkeypatch.setattr(render, "overlay_text", spy)
    opts = VideoOptions(width=96, height=64, fps=4, speed=1.0)
    frames = list(render.frames(mj, opts, ghost=paper, side_by_side=True))
    assert frames[0].shape[1] == 2 * 96
    last = max(k for k, *_ in seen)
    texts = {label: (text, kw) for k, label, text, kw in seen if k == last}
    assert set(texts) == {"MuJoCo", "paper model"}

    def errors(text):
        return [line for line in text.split("\n") if "error" in line or "tilt" in line]

    assert errors(texts["MuJoCo"][0]) != errors(texts["paper model"][0])  # their own numbers
    times = render.frame_times(mj, opts)
    p_mj, p_pa = poses.poses(mj, times), poses.poses(paper, times)
    assert texts["MuJoCo"][0] == original(p_mj, last, "MuJoCo", **texts["MuJoCo"][1])
    assert texts["paper model"][0] == original(p_pa, last, "paper model", **texts["paper model"][1])


def _paper_pixels(img):
    return int(np.sum(np.all(img == overlay.TextPainter.PAPER, axis=2)))


def test_the_legend_shows_only_where_it_fits_and_never_over_a_ball():
    """At 160x120 the legend (two columns in the smallest font) covered most of the frame, the
    ball included: it shows only where it fits, in a bottom corner that leaves the ball free."""
    label = "MuJoCo (ghost: paper model)"
    s = scenario.load("paper-a").replace(**{"simulation.duration": 3.0,
                                            "initial.position": [-4.0, -3.0]})
    tr = ideal.simulate(s, "paper")
    small = VideoOptions(width=160, height=120)
    with render.FrameRenderer(tr, small, ghost="paper model", labels=(label,)) as fr:
        assert fr.legend_patch(label) is None  # it would cover over 30 % of the height
    shown = 0
    for (w, h), camera in [((640, 480), "track"), ((320, 240), "top"), ((640, 480), "top")]:
        opts = VideoOptions(width=w, height=h, camera=camera, fps=5, speed=1.0)
        times = render.frame_times(tr, opts)
        p = poses.poses(tr, times, trail_points=opts.trail_points)
        with render.FrameRenderer(tr, opts, ghost="paper model", labels=(label,)) as fr:
            patch = fr.legend_patch(label)
            assert patch is not None and patch.shape[0] <= 0.3 * h
            for k in range(int(palette.LEGEND_SECONDS * opts.fps)):
                with_legend = fr.frame(p, k, ghost=p, label=label)
                boxes = fr.ball_boxes([p.position[k]])
                plain = fr.frame(p, k, ghost=p, label=label, poster=True)
                rows = slice(h - patch.shape[0], h)
                cols = np.flatnonzero(np.any(with_legend[rows] != plain[rows], axis=(0, 2)))
                if camera == "track":  # the ball in the middle: a corner is always free
                    assert cols.size, (w, h, camera, k)
                if cols.size:
                    shown += 1
                    x0, x1 = cols.min(), cols.max() + 1
                    for b in boxes:  # the legend's box and the ball's do not meet
                        assert b[2] <= x0 or b[0] >= x1 or b[3] <= h - patch.shape[0], (w, h, camera, k)
    assert shown > 10


def test_the_poster_is_the_first_frame_without_the_legend_and_shows_the_ball(tmp_path):
    """The poster was the first frame, legend and all: at 160x120 legend and text hid the ball."""
    from PIL import Image

    s = scenario.load("paper-a").replace(**{"simulation.duration": 1.0})
    tr, ghost = closed_loop.simulate(s), ideal.simulate(s, "paper")
    opts = VideoOptions(width=320, height=240, fps=5, speed=1.0)
    video.write_video(tr, tmp_path / "a.mp4", opts, ghost=ghost, poster=True)
    poster = np.asarray(Image.open(tmp_path / "a.png").convert("RGB"))
    first = video.render_frames(tr, opts, ghost=ghost)[0]
    lower = slice(first.shape[0] // 2, None)  # the legend's half: the status text is on top
    assert _paper_pixels(first[lower]) > 500 and _paper_pixels(poster[lower]) == 0
    assert np.array_equal(poster[: first.shape[0] // 4], first[: first.shape[0] // 4])  # the text
    small = VideoOptions(width=160, height=120, fps=5, speed=1.0)
    video.write_video(tr, tmp_path / "b.mp4", small, ghost=ghost, poster=tmp_path / "b.png")
    poster = np.asarray(Image.open(tmp_path / "b.png").convert("RGB"))
    assert _paper_pixels(poster) == 0  # neither legend nor text over the ball in the middle
    centre = poster[50:70, 70:90].astype(int)
    assert np.abs(centre - np.median(poster, axis=(0, 1))).max() > 60  # the ball, not floor


def test_the_belief_ghost_is_where_the_robot_believed_it_was(tmp_path):
    """A run whose law reads its estimate (a gyro biased 0.2 rad/s about z, odometry only) is
    drawn with its belief as the ghost: the ghost's poses are the recorded belief (x, y and the
    estimated attitude; z the true height), they part from the truth as the bias turns the
    estimated heading, and the legend names it. A run that read the truth has no belief: one line."""
    from spherebot_mj.api import media
    from spherebot_mj.errors import UsageError

    s = scenario.load("paper-a").replace(**{"simulation.duration": 2.0, "sensing.state": "estimated",
                                            "sensing.rate": 200.0, "sensing.gyro_bias": [0.0, 0.0, 0.2]})
    tr = closed_loop.simulate(s)
    b = tr.believed()
    assert b is not None and b.model == "belief" and len(b) == len(tr)
    assert np.array_equal(b.position[:, :2], tr.extras["belief_position"])
    assert np.array_equal(b.position[:, 2], tr.position[:, 2])
    assert np.array_equal(b.rotation, tr.extras["belief_rotation"])
    # the heading error grows as b_z t (the filter's gains pull the tilt, not the heading, back)
    cos = np.einsum("ni,ni->n", b.rotation[:, :, 0], tr.rotation[:, :, 0])
    yaw = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    assert yaw[-1] > 5.0 > yaw[0]
    opts = VideoOptions(width=96, height=72, fps=5.0, speed=1.0, end=2.0)
    frames = media.render_frames(tr, ghost="belief", width=96, height=72, fps=5.0, speed=1.0, end=2.0)
    plain = video.render_frames(tr, opts)
    assert frames.shape == plain.shape and np.abs(frames.astype(int) - plain).mean() > 0.1  # drawn
    entries = palette.legend(ghost=render.LABELS["belief"], overlays={"ghost"})
    assert entries[0][0] == "ghost ball (robot's belief)"
    truth = closed_loop.simulate(scenario.load("paper-a").replace(**{"simulation.duration": 0.1}))
    assert truth.believed() is None
    with pytest.raises(UsageError, match="recorded no belief"):
        media.render_frames(truth, ghost="belief")
