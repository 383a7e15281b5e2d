"""The batch's per-sample metrics (sim/batch_metrics.py) against closed forms: the sloped
formulas on a level floor are the level ones, rolling without slip at MuJoCo's contact point
has no slip, and a ball off the floor has no contact measures."""

import numpy as np

from spherebot_mj import so3
from spherebot_mj.sim.batch_metrics import sample_metrics

R0, G = 0.4, 9.81


def _states(rng, robots=6):
    q = np.zeros((robots, 7))
    q[:, 0:2] = rng.normal(size=(robots, 2))
    q[:, 2] = R0 + rng.uniform(-2e-3, 1e-3, robots)  # most in contact, some just off
    quat = rng.normal(size=(robots, 4))
    q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    v = rng.normal(size=(robots, 6))
    acc = rng.normal(scale=2.0, size=(robots, 3))
    return q, v, acc


def _common(robots):
    return {"radius": np.full(robots, R0), "mu": np.full(robots, 0.7), "g": np.full(robots, G),
            "spin_rate": np.full(robots, 1.0)}


def test_the_sloped_formulas_on_a_level_floor_are_the_level_ones():
    """e3 as the floor's normal: the same metrics (to rounding: the slope's formulas project
    on n where the level ones take components), NaN in the same places."""
    q, v, acc = _states(np.random.default_rng(3))
    level = sample_metrics(q, v, acc, **_common(6))
    sloped = sample_metrics(q, v, acc, **_common(6), normal=np.tile([0.0, 0.0, 1.0], (6, 1)))
    assert level.keys() == sloped.keys()
    for name in level:
        np.testing.assert_allclose(sloped[name], level[name], rtol=1e-12, atol=1e-12, err_msg=name)


def _rolling(normal, rng):
    """States rolling without slip on the plane of ``normal`` through the origin, 1 mm deep:
    the shell's point midway into the overlap at rest."""
    robots = len(normal)
    q, v, _ = _states(rng, robots)
    depth = R0 - 1e-3
    q[:, 0:3] = depth * normal + np.cross(normal, rng.normal(size=(robots, 3)))  # on the plane's offset
    R = so3.quat_to_matrix(q[:, 3:7])
    spatial = np.einsum("nij,nj->ni", R, v[:, 3:6])
    h = 0.5 * (np.einsum("ni,ni->n", q[:, 0:3], normal) + R0)
    v[:, 0:3] = h[:, None] * np.cross(spatial, normal)  # the centre's velocity of no slip
    return q, v


def test_rolling_without_slip_has_no_slip_level_and_sloped():
    rng = np.random.default_rng(5)
    level = np.tile([0.0, 0.0, 1.0], (4, 1))
    q, v = _rolling(level, rng)
    res = sample_metrics(q, v, np.zeros((4, 3)), **_common(4))
    np.testing.assert_allclose(res["slip_speed"], 0.0, atol=1e-12)
    tilt = 0.2
    normal = np.tile([np.sin(tilt), 0.0, np.cos(tilt)], (4, 1))
    q, v = _rolling(normal, rng)
    res = sample_metrics(q, v, np.zeros((4, 3)), **_common(4), normal=normal)
    np.testing.assert_allclose(res["slip_speed"], 0.0, atol=1e-12)
    # at rest on the slope (a = 0), the contact carries the weight: g cos(tilt) along n, g sin(tilt)
    # along the slope, so friction is used at tan(tilt) / mu
    np.testing.assert_allclose(res["friction_utilization"], np.tan(tilt) / 0.7, rtol=1e-12)


def test_off_the_floor_there_is_no_contact():
    q, v, acc = _states(np.random.default_rng(7), 3)
    q[:, 2] = R0 + 0.01
    res = sample_metrics(q, v, acc, **_common(3))
    assert np.isnan(res["slip_speed"]).all() and np.isnan(res["friction_utilization"]).all()
    assert (res["penetration"] == 0.0).all() and (res["normal_force_over_weight"] == 0.0).all()
    assert np.isfinite(res["position_error"]).all() and np.isfinite(res["los_tilt_deg"]).all()
