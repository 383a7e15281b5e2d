"""The cameras see the whole run, the floor's squares are 1 m, overlays have distinct
colours and the status text fits every documented frame size."""

import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj import scenario
from spherebot_mj.sim import ideal
from spherebot_mj.sim.model import compile_model
from spherebot_mj.video import framing, overlay, palette, poses, render, scene_overlays
from spherebot_mj.video.render import VideoOptions

SIZES = [(320, 240), (640, 480), (1280, 720), (1920, 1080)]  # the README's and the issue's


def run_from(x, y, duration=12.0):
    s = scenario.load("paper-a").replace(**{"initial.position": [x, y],
                                            "simulation.duration": duration})
    return ideal.simulate(s, "paper")


@pytest.fixture(scope="module", params=[(-5.0, -5.0), (8.0, 8.0)], ids=["from-5,-5", "from8,8"])
def far(request):
    return run_from(*request.param)


def cameras_of(tr, width, height, reserve=0.0):
    import mujoco

    model = compile_model(tr.scenario)
    framing.frame_cameras(model, [tr.position], radius=tr.scenario.robot.radius,
                          aspect=width / height, reserve_top=reserve)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    return model, data


@pytest.mark.parametrize("camera", ["top", "overview"])
@pytest.mark.parametrize("width, height", SIZES)
def test_top_and_overview_see_every_stored_centre_and_the_target(far, camera, width, height):
    """The top camera was fixed at (2, 1.5, 14): a start at (-5, -5) was off screen."""
    reserve = 0.15
    model, data = cameras_of(far, width, height, reserve)
    r = far.scenario.robot.radius
    ball = np.vstack([far.position + [dx, dy, dz] for dx in (-r, r) for dy in (-r, r) for dz in (-r, r)])
    points = np.vstack([ball, [[0.0, 0.0, 0.0]]])
    px = framing.project(model, data, camera, points, width=width, height=height)
    assert np.all(np.isfinite(px))
    assert px[:, 0].min() >= 0 and px[:, 0].max() <= width
    assert px[:, 1].min() >= reserve * height - 1 and px[:, 1].max() <= height  # below the text
    span = px.max(axis=0) - px.min(axis=0)  # and framed, not lost in a corner
    assert max(span[0] / width, span[1] / (1 - reserve) / height) > 0.4


def test_projection_agrees_with_the_rendered_target_disc():
    """framing.project is the renderer's own camera: the bluish-green disc's pixels sit
    where the origin projects, with the disc's radius (0.25 m) in projected pixels."""
    tr = run_from(-5.0, -5.0, duration=2.0)
    opts = VideoOptions(width=320, height=240, camera="top", overlays=frozenset({"target"}))
    with render.FrameRenderer(tr, opts, frame=[tr.position]) as fr:
        img = fr.frame(poses.poses(tr, np.array([0.0])), 0)
        o, e = framing.project(fr.model, fr.data, "top", np.array([[0, 0, 0], [0.25, 0, 0]]),
                               width=320, height=240)
        start = framing.project(fr.model, fr.data, "top", tr.position[:1], width=320, height=240)[0]
    assert 0 < start[0] < 320 and 0 < start[1] < 240  # the renderer frames the path itself
    c = img.astype(int)  # lit, the disc is brighter than its RGBA: find it by its hue
    green = (c[..., 1] - c[..., 0] > 100) & (c[..., 1] - c[..., 2] > 30)
    near = 3 * (e[0] - o[0])  # around the origin: the legend's swatch is bluish green too
    rr, cc = np.mgrid[:240, :320]
    green &= (np.abs(rr - o[1]) < near) & (np.abs(cc - o[0]) < near)
    rows, cols = np.nonzero(green)
    assert abs(cols.mean() - o[0]) < 1.5 and abs(rows.mean() - o[1]) < 1.5
    assert abs((cols.max() - cols.min() + 1) / 2 - (e[0] - o[0])) < 1.5


def test_floor_squares_are_one_metre():
    """The grid was 2 m while the docs said 1 m: measure the checker's period in the top
    view against the camera's projection of two points 1 m apart."""
    tr = run_from(4.0, 3.0, duration=2.0)
    opts = VideoOptions(width=640, height=480, camera="top", overlays=frozenset())
    with render.FrameRenderer(tr, opts, frame=[tr.position]) as fr:
        img = fr.frame(poses.poses(tr, np.array([0.0])), 0).astype(float).mean(axis=2)
        a, b = framing.project(fr.model, fr.data, "top", np.array([[0, 0, 0], [1, 0, 0]]),
                               width=640, height=480)
    per_metre = b[0] - a[0]
    row = img[int(0.75 * 480)]  # a row clear of the ball and the text
    light = row > np.median(row)
    edges = np.flatnonzero(np.diff(light.astype(int)))  # light/dark changes of the checker
    gaps = np.diff(edges)
    gaps = gaps[gaps > 0.3 * per_metre]  # the darker edge lines make 1-2 px gaps
    assert len(gaps) >= 4
    assert np.median(gaps) == pytest.approx(per_metre, rel=0.05)


def test_overlay_colours_are_distinct_and_said_the_same_everywhere():
    rgb = {k: np.array(v[:3]) for k, v in palette.RGBA.items()}
    keys = sorted(rgb)
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            assert np.linalg.norm(rgb[a] - rgb[b]) > 0.2, (a, b)
    model = compile_model(scenario.load("paper-a"))
    assert np.allclose(model.site("target").rgba, palette.RGBA["target"], atol=1e-6)  # scene.xml
    import importlib
    from pathlib import Path

    fragments = importlib.import_module("spherebot_mj.report.fragments")
    readme = " ".join(Path(__file__).parents[2].joinpath("README.md").read_text().split())
    caption = palette.caption()
    for what, colour, _ in palette.PALETTE.values():
        assert colour in caption and what in caption
        assert colour in readme, f"README does not name the {colour} of the {what}"
    assert caption[1:] in fragments.video_caption()


def test_the_vertical_goes_through_the_centre(monkeypatch):
    """Z_i was a grey stick 1.25 r beside the ball."""
    tr = run_from(1.0, 0.5, duration=1.0)
    drawn = []
    original = scene_overlays.SceneOverlays._arrow

    def spy(self, start, end, rgba, width):
        drawn.append((np.array(start), np.array(end), tuple(rgba)))
        return original(self, start, end, rgba, width)

    monkeypatch.setattr(scene_overlays.SceneOverlays, "_arrow", spy)
    opts = VideoOptions(width=96, height=64, fps=4, speed=1.0, overlays=frozenset({"axes"}))
    p = poses.poses(tr, np.array([0.5]))
    with render.FrameRenderer(tr, opts) as fr:
        fr.frame(p, 0)
    vertical = [(a, b) for a, b, c in drawn if np.allclose(c, palette.RGBA["vertical"])]
    assert len(vertical) == 1
    a, b = vertical[0]
    assert np.allclose(a, p.position[0]) and np.allclose((b - a)[:2], 0) and b[2] > a[2]


@pytest.mark.parametrize("width, height", SIZES)
@pytest.mark.parametrize("label", ["MuJoCo", "MuJoCo (ghost: paper model)",
                                   "rolling model, law ...ests/laws.py:paper_copy (ghost: paper model)"])
def test_the_whole_status_text_fits(width, height, label):
    """At 320x240 'spin error 0.841' lost its unit: the 9 px font made a 74-character line."""
    p, layout = overlay.fit_status(width, height, label)
    lines = overlay.status_lines(label, 40.0, 10.123, 179.9, 12.345, layout=layout,
                                 columns=(width - 2 * p.PAD) // p.cw)
    h, w = p.patch("\n".join(lines)).shape[:2]
    assert w <= width and h <= overlay.MAX_TEXT_HEIGHT * height
    text = " ".join(lines)
    for part in ("t =  40.0 s", "10.123 m", "179.9 deg", "12.345 rad/s"):
        assert part in text
    assert " ".join(label.split()) in text or all(word in text for word in label.split())
    assert p.size_of(["x"])[0] - 2 * p.PAD >= overlay.MIN_FONT  # still a readable size


def test_legend_lists_what_is_drawn_and_shows_first():
    tr = run_from(1.0, 0.5, duration=3.0)
    entries = palette.legend(ghost="paper model", overlays=frozenset(render.OVERLAYS))
    assert [t for t, _ in entries][0] == "line of sight Z_b" and len(entries) == 6
    assert len(palette.legend(ghost=None, overlays=frozenset({"trail"}))) == 1
    rough = sb.load_scenario("patch-paper-a", **{"ground.obstacles": [[2, -2, 1, 1, 0.1, 0]],
                                                  "ground.roughness_amplitude": 0.01}).ground
    floor = palette.legend(ghost=None, overlays=frozenset({"trail"}), ground=rough)[1:]
    assert [t for t, _ in floor] == ["floor of friction 0.05", "obstacle", "bumps up to 1 cm"]
    opts = VideoOptions(width=320, height=240, fps=10, speed=1.0)
    frames = list(render.frames(tr, opts, ghost=tr))
    def has_swatch(img):  # the legend's light box, in the lower half (the status text is on top)
        return np.sum(np.all(img[img.shape[0] // 2:] == overlay.TextPainter.PAPER, axis=2)) > 500

    n = int(palette.LEGEND_SECONDS * opts.fps)
    assert all(has_swatch(f) for f in frames[:n]) and not any(has_swatch(f) for f in frames[n:])


def test_the_band_kept_for_the_text_fits_the_longest_label():
    """The band was sized for a 24-character placeholder: a long label's text covered the
    top of the framed path."""
    import mujoco

    tr = run_from(8.0, 8.0, duration=4.0)
    long = "rolling model, law ...ests/laws.py:paper_copy (ghost: paper model)"
    for width, height in SIZES[:2]:
        opts = VideoOptions(width=width, height=height, camera="top")
        p, layout = overlay.fit_status(width, height, long)
        lines = overlay.status_lines(long, 0, 0, 0, 0, layout=layout, columns=(width - 2 * p.PAD) // p.cw)
        band = p.size_of(lines)[0]
        with render.FrameRenderer(tr, opts, frame=[tr.position], labels=(long,)) as fr:
            mujoco.mj_kinematics(fr.model, fr.data)
            mujoco.mj_camlight(fr.model, fr.data)
            r = tr.scenario.robot.radius
            pts = np.vstack([tr.position + [0, dy, 0] for dy in (-r, r)])
            px = framing.project(fr.model, fr.data, "top", pts, width=width, height=height)
        assert px[:, 1].min() >= band, (width, height, px[:, 1].min(), band)


def test_the_legend_shows_without_the_text_overlay():
    tr = run_from(1.0, 0.5, duration=1.0)
    opts = VideoOptions(width=320, height=240, fps=10, speed=1.0, overlays=frozenset({"axes", "trail"}))
    first = next(iter(render.frames(tr, opts)))
    assert np.sum(np.all(first == overlay.TextPainter.PAPER, axis=2)) > 500
