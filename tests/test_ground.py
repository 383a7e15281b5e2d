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


def test_the_paper_s_rest_on_a_slope_is_solved_exactly():
    """On 10 deg with kp = 3 the linearisation m g sin(alpha) / kp says 2.271 m downhill; the law's
    torque against gravity's moment, solved, says 2.341 m from the target in the plane and 0.147 m
    across. A ball of equal moments ends there in the rolling model to 1e-9 m, spinning about the
    normal at the solved rate; one of unequal moments (0.3, 0.4, 0.5) creeps around it within 1 cm."""
    import warnings

    import spherebot_mj as sb
    from spherebot_mj import measures
    from spherebot_mj.errors import SpherebotWarning

    over = {"ground.slope_deg": 10.0, "ground.slope_azimuth_deg": 30.0, "controller.kp": 3.0,
            "simulation.duration": 100.0}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)  # equal moments: outside the paper's Assumption 1
        s = sb.load_scenario("paper-a", **over, **{"robot.inertia": [0.4, 0.4, 0.4]})
    n = np.array(s.ground.normal)
    x, y, c = ground.paper_rest(n, weight_lever=4.0 * 9.81 * 0.4, radius=0.4, kp=3.0, kv=1.0, inertia=0.4)
    at = ground.in_plane([x, y], n)
    assert np.linalg.norm(at) == pytest.approx(2.3408, abs=1e-4)
    assert abs(at @ np.cross(n, ground.downhill(n))) == pytest.approx(0.1469, abs=1e-4)
    assert 4.0 * 9.81 * math.sin(math.radians(10.0)) / 3.0 == pytest.approx(2.2713, abs=1e-4)  # 3.1 % short
    tr = sb.simulate(s, model="rolling")
    np.testing.assert_allclose(tr.position[-1, :2], [x, y], atol=1e-9)
    assert float(n @ (tr.rotation[-1] @ tr.angular_velocity[-1])) == pytest.approx(c, abs=1e-9)
    tr = sb.simulate(sb.load_scenario("paper-a", **over), model="rolling")  # J = (0.3, 0.4, 0.5)
    loop = tr.position[-2000:, :2]
    assert np.linalg.norm(loop.mean(axis=0) - [x, y]) < 0.01 and np.ptp(loop, axis=0).max() < 0.01
    assert float(measures.position_error(tr.position[-1:, :2], n)[0]) == pytest.approx(2.341, abs=0.012)


def _independent_incline(alpha, phi, J, m, r, g, t):
    """A ball of body inertia diag(J) released at rest, R = I, rolling without slip on the plane:
    d/dt (R J R^T Omega + m r^2 (I - n n^T) Omega) = m g r e3 x n about the contact point, in
    world axes, written here apart from the package's rolling model. (centre along d, across the
    slope, friction needed) at the times t."""
    from scipy.integrate import solve_ivp

    n, e3, Jb = np.array(ground.normal(alpha, phi)), np.array([0.0, 0.0, 1.0]), np.diag(J)

    def hat(v):
        return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])

    def f(_t, u):
        R, Om = u[:9].reshape(3, 3), u[9:12]
        Jw = R @ Jb @ R.T
        dOm = np.linalg.solve(Jw + m * r * r * (np.eye(3) - np.outer(n, n)),
                              m * g * r * np.cross(e3, n) - (hat(Om) @ Jw - Jw @ hat(Om)) @ Om)
        return np.concatenate([(hat(Om) @ R).ravel(), dOm, r * np.cross(Om, n)])

    sol = solve_ivp(f, (0.0, t[-1]), np.concatenate([np.eye(3).ravel(), np.zeros(6)]), t_eval=t,
                    rtol=1e-12, atol=1e-12)
    d = ground.downhill(n)
    acc = np.array([r * np.cross(f(0.0, u)[9:12], n) for u in sol.y.T])
    p = sol.y[12:15].T
    return p @ d, p @ np.cross(n, d), ground.friction_needed(acc, n, g)


def test_the_incline_closed_forms_need_a_principal_axis_across_the_slope():
    """a = g sin(alpha) / (1 + k) and mu >= tan(alpha) k / (1 + k) hold when the axis across the
    slope is a principal axis (the tests above). Towards 37 deg with J = diag(0.3, 0.4, 0.5) it is
    not: the ball goes 1.0929 m down in 2 s, between what k = J1 and k = J3 give and what no
    principal moment gives, drifts 2.3 cm across, and at 60 deg needs friction up to 4.26 (a principal axis:
    0.67). The rolling model agrees with an independent ODE."""
    m, r = 4.0, 0.4
    for alpha in (5.0, 60.0):
        s = incline(alpha, 37.0)
        tr = ideal.simulate(s, "rolling")
        along, across, mu = _independent_incline(alpha, 37.0, s.robot.inertia, m, r, G, tr.t)
        n = np.array(s.ground.normal)
        d = ground.downhill(n)
        np.testing.assert_allclose(tr.position @ d - tr.position[0] @ d, along, atol=1e-8)
        np.testing.assert_allclose(tr.position @ np.cross(n, d) - tr.position[0] @ np.cross(n, d), across,
                                   atol=1e-8)
        np.testing.assert_allclose(tr.extras["mu_required"], mu, rtol=1e-6, atol=1e-9)
        if alpha == 5.0:
            assert along[-1] == pytest.approx(1.0929, abs=1e-4)
            assert across[-1] == pytest.approx(0.0232, abs=1e-4)
            reach = [G * math.sin(math.radians(alpha)) / (1 + J / (m * r * r)) * 2.0 for J in (0.5, 0.3)]
            assert reach[0] < along[-1] < reach[1]
            k = G * math.sin(math.radians(alpha)) * 2.0 / along[-1] - 1  # the k its end point would say
            assert min(abs(k * m * r * r / J - 1) for J in s.robot.inertia) > 0.01  # no moment of the body's
        else:
            k = 0.4 / (m * r * r)
            assert mu.max() == pytest.approx(4.26, abs=0.01)
            assert math.tan(math.radians(60.0)) * k / (1 + k) == pytest.approx(0.666, abs=1e-3)
