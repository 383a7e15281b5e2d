"""The line-of-sight law that budgets the start's momentum: its branch-free arithmetic is the
line-of-sight law with the rolling-rate bound its docstring derives from M, and it is compiled
and run with the wheels' momentum on every path."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spherebot_mj.control.los import line_of_sight
from spherebot_mj.control.los_momentum import los_momentum
from spherebot_mj.control.registry import BUILTIN

ROBOT = (0.4, 4.0, (0.295, 0.395, 0.495))


def fits(a, b, L):
    """The largest lam with |a - b lam| <= L (complex a, b), or the lam of least |a - b lam|."""
    pr = (a * np.conj(b)).real
    return (pr + math.sqrt(max(0.0, pr * pr - abs(b) ** 2 * (abs(a) ** 2 - L * L)))) / abs(b) ** 2


def along(e, s, M, g, c, L, kg):
    """The docstring's rate along the unit complex e of Omega_h: the motors supply i (s M_h - c lam e),
    which must fit beside kg g for either phase."""
    return min(fits(1j * s * M + z * kg * g, 1j * c * e, L) for z in (1.0, -1.0))


def settled(x, y, u, Tp, H, s, sigma_max):
    """The docstring's direction Omega_h settles into at the bound u: A = i U_c / s, U_c = f U."""
    r, m, J = ROBOT
    roll = max(J) + m * r * r
    u_max = min(2.0, u, H / (3 * roll))
    sigma = min(sigma_max, Tp / (roll * u_max))
    P = complex(x, y) / r
    Ps = P / math.sqrt(1 + abs(P) ** 2 * (sigma / (2 * u_max)) ** 2)
    k1, k2 = 1j * sigma ** 2 / s, 2 * sigma + 1j * (s - sigma ** 2 / s)
    f = 1.0
    for _ in range(6):
        f = 1 / math.sqrt(1 + abs(k1 * Ps / (1 + 1j * f * k2 / s)) ** 2 / u_max ** 2)
    Omega = 1j * (-f * k1 * Ps / (1 + 1j * f * k2 / s))
    return Omega / abs(Omega)


def bound(x, y, R, w, h, T, H, s, load=0.9, u_min=0.05, sigma_max=1.0, share=0.5, floor=0.3, near_d=0.5,
          steer=1.0):
    """u_max, sigma, the travel spin and the position the loop sees, from the docstring, with
    numpy: M = R (J w + h) + m r^2 (R w)_h."""
    r, m, J = ROBOT
    Rm = np.array(R).reshape(3, 3)
    Om = Rm @ np.array(w)
    M = Rm @ (np.array(J) * w + np.array(h)) + m * r * r * np.array([Om[0], Om[1], 0.0])
    hw = Rm @ np.array(h)
    Tp = T * max(0.0, 1.0 - math.hypot(hw[0], hw[1]) / H)
    Mh, g = complex(M[0], M[1]), complex(hw[0], hw[1])
    # the travel spin: holding M_h at most share of the load far off, s within near_d of the target
    phi = min(1.0, max(floor, share * load * Tp / (abs(s) * abs(Mh))))
    near = 1.0 / (1.0 + ((x * x + y * y) / near_d ** 2) ** 2)
    s = s * (phi + (1.0 - phi) * near)
    c = M[2] + m * r * r * s
    u_t = max(u_min, (load * Tp - abs(s) * abs(Mh)) / abs(c))
    # steering: the target turned by the offset of the way it settles into from the line home
    es, eh = settled(x, y, u_t, Tp, H, s, sigma_max), complex(y, -x) / math.hypot(x, y)
    b = steer * (1.0 - near) * (1.0 - phi) / (1.0 - floor)
    turn = (1.0 - b) + b * eh * np.conj(es)
    P = turn / abs(turn) * complex(x, y)
    x, y = P.real, P.imag
    # along the plain law's U at sigma_max (complex), Omega_h = i U
    U = (-1j * sigma_max ** 2 / s * complex(x, y) / r
         - (2 * sigma_max + 1j * (s - sigma_max ** 2 / s)) * complex(Rm[0, 2], Rm[1, 2]))
    u_t = max(u_t, along(1j * U / abs(U), s, Mh, g, c, load * T, load * T / H))
    u = u_t
    for _ in range(2):
        u = max(u_t, along(settled(x, y, u, Tp, H, s, sigma_max), s, Mh, g, c, load * T, load * T / H))
    roll = max(J) + m * r * r
    u_max = min(2.0, u, H / (3 * roll))
    sigma = min(sigma_max, Tp / (roll * u_max))
    return u_max, sigma, s, x, y


def test_the_rate_along_a_direction_is_where_the_worst_wheel_phase_meets_the_load():
    """A horizontal wheel at the angle phi sees the torque tau = i (s M_h - c lam e) and the momentum
    g as their components along (cos phi, sin phi); it needs |tau_phi| <= load T - kg |g_phi|. At the
    law's lam that holds for every phi with equality at the worst one (sampled over a turn)."""
    from spherebot_mj.control.los_momentum import along as law_along

    rng = np.random.default_rng(2)
    phi = np.linspace(0, 2 * np.pi, 20001)
    ax = np.cos(phi) + 1j * np.sin(phi)
    checked = 0
    for _ in range(200):
        M, g = complex(*rng.normal(0, 0.2, 2)), complex(*rng.normal(0, 0.2, 2))
        e = np.exp(1j * rng.uniform(0, 2 * np.pi))
        s, cs, L, kg = float(rng.choice([1.0, -1.5])), float(rng.uniform(-1.5, 1.5)), 0.45, 0.15
        lam = law_along(e.real, e.imag, M.real, M.imag, g.real, g.imag, abs(M), cs, abs(cs) + 1e-9, s, kg, L)
        assert lam == pytest.approx(along(e, s, M, g, cs, L, kg), rel=1e-6, abs=1e-9)
        tau = 1j * (s * M - cs * lam * e)
        need = np.abs((tau * np.conj(ax)).real) + kg * np.abs((g * np.conj(ax)).real)
        zero = np.abs((1j * s * M * np.conj(ax)).real) + kg * np.abs((g * np.conj(ax)).real)
        if zero.max() <= L and lam > 0:  # it fits at rest: lam is the largest rate that fits
            assert need.max() == pytest.approx(L, rel=1e-6)
            tau2 = 1j * (s * M - cs * 1.01 * lam * e)
            assert (np.abs((tau2 * np.conj(ax)).real) + kg * np.abs((g * np.conj(ax)).real)).max() > L
            checked += 1
    assert checked > 50


def test_the_branch_free_law_is_line_of_sight_with_the_momentum_bound():
    r, m, J = ROBOT
    rng = np.random.default_rng(5)
    binds = set()
    for R in Rotation.random(30, random_state=4).as_matrix():
        x, y = rng.uniform(-6, 6, 2)
        w = tuple(rng.normal(0, 1, 3))
        h = tuple(rng.normal(0, 0.4, 3))
        s = float(rng.choice([1.0, -1.5, 2.0]))
        u_max, sigma, st, xs, ys = bound(x, y, tuple(R.ravel()), w, h, 0.5, 3.0, s)
        binds.add("floor" if u_max == 0.05 else "load" if u_max < 3.0 / (3 * 1.135) else "momentum")
        binds.add("travel spin" if st != s else "target spin")
        binds.add("steered" if abs(xs - x) > 1e-3 else "not steered")
        got = los_momentum(x, y, tuple(R.ravel()), w, h, r, m, *J, 0.5, 3.0, s=s)
        p_max = 2 * u_max / sigma
        want = line_of_sight(xs, ys, tuple(R.ravel()), w, r, m, *J, st, sigma, 8.0, u_max, 1.0,
                             1 / p_max ** 2)
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9)
    assert {"floor", "load", "travel spin", "target spin", "steered", "not steered"} <= binds


def test_from_rest_it_is_the_budget_bound_less_the_headroom():
    """M = 0 and the wheels empty: u_max = load T / (m r^2 |s|), los-budget's bound times load,
    whatever the position (the torque is the line-of-sight law's with those numbers)."""
    r, m, J = ROBOT
    eye = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    u = 0.9 * 0.5 / (m * r * r)
    sigma = min(1.0, 0.5 / ((max(J) + m * r * r) * u))
    for x, y in ((4.0, 3.0), (-0.3, 0.1)):
        got = los_momentum(x, y, eye, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), r, m, *J, 0.5, 3.0)
        want = line_of_sight(x, y, eye, (0.0, 0.0, 0.0), r, m, *J, 1.0, sigma, 8.0, u, 1.0,
                             (sigma / (2 * u)) ** 2)
        np.testing.assert_allclose(got, want, rtol=1e-7)


def test_it_asks_for_the_wheels_momentum_and_claims_the_line_of_sight():
    law = BUILTIN["los-momentum"]
    assert law.uses_momentum and "line_of_sight" in law.guarantees


def test_compiled_into_mujoco_it_follows_the_rolling_model_from_a_spinning_start():
    """Upright at (4, 3) spinning at the target rate, the default wheels, 10 s: MuJoCo (the law
    compiled into mjcb_control with the wheels' momentum) follows the rolling model within 5 mm
    and neither saturates a motor beyond the start (measured 5.3 %, all at t = 0 as the inner loop
    takes hold; the first bound 4.9 %; los-budget: a motor at its limit in every sample)."""
    from spherebot_mj import scenario
    from spherebot_mj.checks import wheels as wheel_checks
    from spherebot_mj.sim import closed_loop, ideal

    s = scenario.load("wheels-los-a").replace(**{
        "controller.law": "los-momentum", "initial.rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
        "initial.angular_velocity": [0.0, 0.0, 1.0], "simulation.duration": 10.0})
    mj, rl = closed_loop.simulate(s), ideal.simulate(s, "rolling")
    assert mj.info["controller"]["path"] == "compiled"
    assert np.abs(mj.position[:, :2] - rl.position[:, :2]).max() < 5e-3
    for tr in (mj, rl):
        assert wheel_checks.assess(tr)["saturated_fraction"] < 0.1
    old = ideal.simulate(s.replace(**{"controller.law": "los-budget"}), "rolling")
    assert wheel_checks.assess(old)["saturated_fraction"] > 0.9


def test_a_start_near_the_bound_rolls_home_along_the_way_it_settles_into():
    """wheel-sizing's run 98 (I_a 0.005 kg m^2, 600 rad/s, 0.35 N m; 5.7 m off, |M_h| 86 % of what
    the wheels hold): bounded along the plain law's direction alone, which far off is 90 degrees
    from the way it rolls, the rate sat at u_min and the ball crawled home at 1.4 cm/s, 0.25 m off
    after 300 s. Along the way it settles into it rolls home: settled within 80 s (measured 58 s,
    rolling model), a motor at its limit in under 20 % of its samples (measured 11 %, all while
    it comes upright and sets off), not the saturated limit cycle of los-budget (100 %)."""
    from spherebot_mj.checks import metrics
    from spherebot_mj.checks import wheels as wheel_checks
    from spherebot_mj.sim import ideal
    from spherebot_mj.sweeps import spec

    s = spec.load("wheel-sizing").scenario(98).replace(**{"simulation.duration": 80.0})
    assert s.controller.law == "los-momentum"
    tr = ideal.simulate(s, "rolling")
    assert metrics.position_error(tr)[-1] < s.checks.position_tolerance
    assert metrics.los_tilt_deg(tr)[-1] < s.checks.los_tolerance_deg
    assert metrics.spin_error(tr)[-1] < s.checks.spin_tolerance
    assert wheel_checks.assess(tr)["saturated_fraction"] < 0.2


def test_a_start_that_crawled_at_the_target_spin_travels_at_a_lower_one_and_comes_home():
    """wheel-sizing's run 42 (I_a 0.003 kg m^2, 600 rad/s, 0.35 N m; 5.7 m off, |M_h| 96 % of what
    the wheels hold): at the target spin no rate home fits beside the load of holding M_h, and the
    law before (spin_floor 1, steer 0: that law bit for bit) crawled at u_min, 4.0 m off after
    150 s (rolling model). Travelling at a reduced spin and steered straight home it settles within
    80 s (measured 64 s; MuJoCo 64 s), every claim met at the end, and a motor at its limit in under
    10 % of its samples (measured 1 % in MuJoCo); after 40 s the law before is still more than 4 m
    off (measured 5.4 m at 37.5 s)."""
    from spherebot_mj.checks import metrics
    from spherebot_mj.checks import wheels as wheel_checks
    from spherebot_mj.sim import ideal
    from spherebot_mj.sweeps import spec

    s = spec.load("wheel-sizing").scenario(42).replace(**{"simulation.duration": 80.0})
    tr = ideal.simulate(s, "rolling")
    assert metrics.position_error(tr)[-1] < s.checks.position_tolerance
    assert metrics.los_tilt_deg(tr)[-1] < s.checks.los_tolerance_deg
    assert metrics.spin_error(tr)[-1] < s.checks.spin_tolerance
    assert wheel_checks.assess(tr)["saturated_fraction"] < 0.1
    before = ideal.simulate(s.replace(**{"simulation.duration": 40.0, "controller.spin_floor": 1.0,
                                         "controller.steer": 0.0}), "rolling")
    assert metrics.position_error(before)[-1] > 4.0
