"""A sloped floor: the plane's geometry, and the closed forms of a ball on an incline in the
rolling model and in MuJoCo (free rolling, sliding below the friction bound, the paper's law
settling downhill), with a level floor unchanged."""

import math

import numpy as np
import pytest

from spherebot_mj import ground, scenario, so3
from spherebot_mj.checks import metrics
from spherebot_mj.errors import ScenarioError
from spherebot_mj.sim import closed_loop, engine, ideal

from . import laws

G = 9.81


def incline(slope=5.0, azimuth=0.0, **changes):
    """The paper's robot released at rest at the origin, R = I, no torque, on a slope."""
    return scenario.load("paper-a").replace(**{
        "ground.slope_deg": slope, "ground.slope_azimuth_deg": azimuth, "controller.law": laws.spec("zero"),
        "initial.position": [0.0, 0.0], "initial.rotation": np.eye(3).tolist(), "simulation.duration": 2.0,
        **changes})


@pytest.mark.parametrize("slope, azimuth", [(5.0, 0.0), (20.0, 135.0), (60.0, -80.0)])
def test_the_plane_geometry(slope, azimuth):
    n = np.array(ground.normal(slope, azimuth))
    assert np.linalg.norm(n) == pytest.approx(1.0) and math.degrees(math.acos(n[2])) == pytest.approx(slope)
    d = ground.downhill(n)
    assert d @ n == pytest.approx(0.0, abs=1e-15) and d[2] < 0  # within the plane, going down
    assert math.degrees(math.atan2(d[1], d[0])) == pytest.approx(azimuth)
    np.testing.assert_allclose(so3.quat_to_matrix(np.array(ground.quat(n))) @ [0, 0, 1], n, atol=1e-15)
    x, y = 1.3, -0.7  # a point of the plane is perpendicular to n
    assert np.dot([x, y, ground.height(x, y, n)], n) == pytest.approx(0.0, abs=1e-15)
    assert ground.normal(0.0, azimuth) == (0.0, 0.0, 1.0)


@pytest.mark.parametrize("azimuth, axis", [(0.0, 1), (90.0, 0)])
def test_a_ball_rolls_down_an_incline_at_g_sin_alpha_over_1_plus_k(azimuth, axis):
    """a = g sin(alpha) / (1 + k), k = J_axis / (m r^2), the axis of rolling the body axis
    across the slope (y for a slope falling along x, x for one falling along y): the rolling
    model to 1e-9, MuJoCo within 1e-3 (its contact lever is shorter by half the penetration,
    4.6e-4 relative; measured 3.5e-4)."""
    s = incline(azimuth=azimuth)
    k = s.robot.inertia[axis] / (s.robot.mass * s.robot.radius ** 2)
    expect = G * math.sin(math.radians(5.0)) / (1 + k)
    d = ground.downhill(s.ground.normal)
    for tr, tol in ((ideal.simulate(s, "rolling"), 1e-9), (closed_loop.simulate(s), 1e-3)):
        along = tr.position @ d  # the distance travelled down the plane (it starts at the origin's centre)
        along = along - along[0]
        a = 2 * np.polyfit(tr.t, along, 2)[0]
        assert a == pytest.approx(expect, rel=tol), (tr.model, a, expect)
        across = np.cross(d, s.ground.normal)
        assert np.abs(tr.position @ across).max() < 1e-6  # straight down the slope


def test_below_the_friction_bound_it_slides_and_above_it_rolls():
    """Rolling needs mu >= tan(alpha) k / (1 + k) (the rolling model's mu_required, exactly);
    at 0.6 of that bound MuJoCo's ball slides with a = g (sin alpha - mu cos alpha), at 1.5 of it
    it rolls with no slip (soft friction's creep aside: < 0.1 mm/s)."""
    s = incline()
    a5 = math.radians(5.0)
    k = s.robot.inertia[1] / (s.robot.mass * s.robot.radius ** 2)
    bound = math.tan(a5) * k / (1 + k)
    rolled = ideal.simulate(s, "rolling")
    np.testing.assert_allclose(rolled.extras["mu_required"], bound, rtol=1e-9)
    d = ground.downhill(s.ground.normal)
    mu = 0.6 * bound
    slid = closed_loop.simulate(s.replace(**{"contact.friction": mu}))
    a = 2 * np.polyfit(slid.t, slid.position @ d, 2)[0]
    assert a == pytest.approx(G * (math.sin(a5) - mu * math.cos(a5)), rel=1e-3)
    assert np.nanmax(slid.extras["slip_speed"][50:]) > 0.1
    held = closed_loop.simulate(s.replace(**{"contact.friction": 1.5 * bound}))
    assert np.nanmax(held.extras["slip_speed"]) < 1e-4
    assert np.nanmax(held.extras["friction_utilization"]) == pytest.approx(1 / 1.5, rel=0.02)


def test_the_papers_law_settles_downhill_by_m_g_sin_alpha_over_kp():
    """Without integral action the paper's law holds the ball where its position torque meets
    gravity's moment: about m g sin(alpha) / kp downhill (0.684 m at 5 deg). Measured at 40 s:
    0.692 m downhill and 4 cm across, in both models, within 1 mm of each other. The paper's
    model knows no slope, and still goes home."""
    s = scenario.load("paper-a").replace(**{"ground.slope_deg": 5.0})
    expect = s.robot.mass * G * math.sin(math.radians(5.0)) / s.controller.law_params["kp"]
    d = ground.downhill(s.ground.normal)
    ends = []
    for tr in (ideal.simulate(s, "rolling"), closed_loop.simulate(s)):
        offset = ground.in_plane(tr.position[-1, :2], s.ground.normal)
        assert offset @ d == pytest.approx(expect, rel=0.03)
        assert metrics.position_error(tr)[-1] == pytest.approx(np.linalg.norm(offset))
        assert metrics.position_error(tr)[-1] > 50 * s.checks.position_tolerance  # the claim fails
        ends.append(tr.position[-1])
    assert np.linalg.norm(ends[0] - ends[1]) < 1e-3
    assert metrics.position_error(ideal.simulate(s, "paper"))[-1] < 1e-6


def test_the_batched_engine_measures_the_slope_as_the_single_run():
    s = incline(slope=10.0, azimuth=30.0, **{"simulation.integrator": "implicitfast"})
    single = closed_loop.simulate(s)
    res = engine.simulate_batch([s, s.replace(**{"ground.slope_deg": 0.0})], record=True)
    assert np.array_equal(res.qpos[0], single.extras["qpos"])
    np.testing.assert_allclose(res.position_error[0], metrics.position_error(single), rtol=1e-12)
    assert np.nanmax(np.abs(res.slip_speed[0] - single.extras["slip_speed"])) < 1e-5
    util = single.extras["friction_utilization"]
    assert np.nanmax(np.abs(res.friction_utilization[0, 1:] - util[1:])) < 0.01
    assert res.position_error[1, -1] < 1e-9  # the level robot of the batch stays put


@pytest.mark.parametrize("changes, message", [
    ({"ground.slope_deg": 90.0}, "a slope is below 90 deg"),
    ({"ground.slope_deg": -3.0}, r"ground.slope_deg = -3.0: must be >= 0"),
    ({"ground.slope": 5.0}, "did you mean 'slope_deg'"),
])
def test_bad_ground_is_one_line(changes, message):
    with pytest.raises(ScenarioError, match=message) as info:
        scenario.load("paper-a").replace(**changes)
    assert "\n" not in str(info.value)
