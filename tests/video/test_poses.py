"""video/poses.py: what a frame draws, interpolated from the stored run."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spherebot_mj import scenario, so3
from spherebot_mj.sim import ideal
from spherebot_mj.video import poses


def _at_rest(w, spin_rate=1.0, quat=(1.0, 0.0, 0.0, 0.0)):
    return poses.Poses(np.zeros(1), np.array([[3.0, 4.0, 0.2]]), np.array([quat]), np.array([w]),
                       spin_rate=spin_rate)


def test_the_status_reads_the_spin_error_against_the_laws_own_spin():
    """A ball upright at (3, 4) spinning at 2 rad/s about the vertical: 0 spin error for a law
    that claims s = 2, 1 rad/s for one that claims 1, 3 for s = -1 (the other sense); tilted a
    quarter turn about x, its line of sight is 90 degrees off."""
    t, err, tilt, spin = poses.status(_at_rest((0.0, 0.0, 2.0), spin_rate=2.0), 0)
    assert (t, err, tilt, spin) == (0.0, 5.0, 0.0, 0.0)
    assert poses.status(_at_rest((0.0, 0.0, 2.0)), 0)[3] == 1.0
    assert poses.status(_at_rest((0.0, 0.0, 2.0), spin_rate=-1.0), 0)[3] == 3.0
    quarter = (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0)  # (w, x, y, z)
    assert poses.status(_at_rest((0.0, 0.0, 0.0), quat=quarter), 0)[2] == pytest.approx(90.0)


def test_poses_carry_the_scenarios_spin_and_interpolate_the_short_way():
    """A stored run of los-a with s = 2: its poses carry that spin. Its stored quaternions with
    every other one negated (the same rotations) give the same poses between samples: the
    interpolation keeps neighbours on one hemisphere."""
    s = scenario.load("los-a").replace(**{"controller.s": 2.0, "simulation.duration": 1.0})
    tr = ideal.simulate(s, "rolling")
    times = np.linspace(0.0, 1.0, 37)
    p = poses.poses(tr, times)
    assert p.spin_rate == 2.0 and p.quat.shape == (37, 4)
    np.testing.assert_allclose(np.linalg.norm(p.quat, axis=1), 1.0, rtol=1e-12)
    q = so3.quat_from_matrix(tr.rotation)
    q[1::2] *= -1
    tr.extras["qpos"] = np.hstack([tr.position, q])
    flipped = poses.poses(tr, times)
    np.testing.assert_allclose(flipped.rotation, p.rotation, atol=1e-12)
