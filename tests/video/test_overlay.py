"""Overlays computed off the GL path: the text painter and the simplified trail."""

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.sim import closed_loop, ideal
from spherebot_mj.video import overlay, poses, render
from spherebot_mj.video.render import VideoOptions


@pytest.fixture(scope="module")
def runs():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 6.0})
    return closed_loop.simulate(s), ideal.simulate(s, "paper")


def test_text_painter_draws_dark_glyphs_on_a_light_box():
    tp = overlay.TextPainter(14)
    a = tp.patch("t = 1.0 s")
    b = tp.patch("t = 1.0 s\nposition error 0.123 m")
    assert a.dtype == np.uint8 and a.shape[2] == 3
    assert b.shape[0] > a.shape[0] and b.shape[1] > a.shape[1]  # a line more, and longer
    assert a.min() < 80 and np.median(a) > 200  # ink on paper
    assert not np.array_equal(tp.patch("t = 1.0 s"), tp.patch("t = 2.0 s"))
    assert np.array_equal(tp.patch("\u03c9 = 1"), tp.patch("? = 1"))  # non-ASCII: drawn as "?"


def _distance_to_polyline(points, line):
    a, b = line[:-1], line[1:]
    d = b - a
    t = np.clip(np.einsum("mk,nmk->nm", d, points[:, None] - a) / np.einsum("mk,mk->m", d, d), 0, 1)
    nearest = a + t[..., None] * d
    return np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)


def test_trail_simplification_stays_within_its_tolerance():
    t = np.linspace(0, 2 * np.pi, 2001)
    xy = np.column_stack([np.cos(t), np.sin(2 * t)]) * 2.0  # a figure of eight, 2 m
    for tol in (0.002, 0.01, 0.05):
        keep = overlay.simplify(xy, tol)
        assert keep[0] == 0 and keep[-1] == len(xy) - 1
        assert _distance_to_polyline(xy, xy[keep]).max() <= tol + 1e-12
    assert len(overlay.simplify(xy, 0.002)) > len(overlay.simplify(xy, 0.05)) > 4
    line = np.column_stack([np.linspace(0, 1, 50), np.zeros(50)])
    assert overlay.simplify(line, 1e-9).tolist() == [0, 49]  # a straight path is one segment


def test_trail_follows_the_stored_path_with_few_vertices(runs):
    mj, _ = runs
    times = render.frame_times(mj, VideoOptions())
    p = poses.poses(mj, times, trail_points=32)
    assert p.path is not None and 2 < len(p.path) <= 32
    r = mj.scenario.robot.radius
    # within r / 80 (the 6 s run needs fewer than 32 vertices for that: no coarsening)
    assert _distance_to_polyline(mj.position[:, :2], p.path[:, :2]).max() <= r / 80
    k = len(times) // 2
    trail = p.trail(k)
    assert np.allclose(trail[-1, :2], p.position[k, :2])  # it ends at the ball
    assert np.all(p.path_t[: len(trail) - 1] <= times[k])
