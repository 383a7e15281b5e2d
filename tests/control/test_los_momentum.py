"""The line-of-sight law that budgets the start's momentum: its branch-free arithmetic is the
line-of-sight law with the rolling-rate bound its docstring derives from M, and it is compiled
and run with the wheels' momentum on every path."""

import math

import numpy as np
from scipy.spatial.transform import Rotation

from spherebot_mj.control.los import line_of_sight
from spherebot_mj.control.los_momentum import los_momentum
from spherebot_mj.control.registry import BUILTIN

ROBOT = (0.4, 4.0, (0.295, 0.395, 0.495))


def bound(x, y, R, w, h, T, H, s, load=0.9, u_min=0.05, sigma_max=1.0):
    """u_max and sigma from the docstring, with numpy: M = R (J w + h) + m r^2 (R w)_h."""
    r, m, J = ROBOT
    Rm = np.array(R).reshape(3, 3)
    Om = Rm @ np.array(w)
    M = Rm @ (np.array(J) * w + np.array(h)) + m * r * r * np.array([Om[0], Om[1], 0.0])
    hw = Rm @ np.array(h)
    Tp = T * max(0.0, 1.0 - math.hypot(hw[0], hw[1]) / H)
    c = M[2] + m * r * r * s
    L, Mh = load * Tp, np.array([M[0], M[1]])
    # the plain law's U at sigma_max (complex), and the direction it rolls: Omega_h = (-Im U, Re U)
    U = (-1j * sigma_max ** 2 / s * complex(x, y) / r
         - (2 * sigma_max + 1j * (s - sigma_max ** 2 / s)) * complex(Rm[0, 2], Rm[1, 2]))
    d = np.array([-U.imag, U.real]) / abs(U)
    # the largest lam >= 0 with |s M_h - c lam d| <= L, and at least the bound for any direction
    p = s * np.sign(c) * (Mh @ d)
    along = (p + math.sqrt(max(0.0, p * p - s * s * (Mh @ Mh) + L * L))) / abs(c)
    u_t = max(u_min, along, (L - abs(s) * math.hypot(*Mh)) / abs(c))
    roll = max(J) + m * r * r
    u_max = min(2.0, u_t, H / (3 * roll))
    sigma = min(sigma_max, Tp / (roll * u_max))
    return u_max, sigma


def test_the_branch_free_law_is_line_of_sight_with_the_momentum_bound():
    r, m, J = ROBOT
    rng = np.random.default_rng(5)
    binds = set()
    for R in Rotation.random(30, random_state=4).as_matrix():
        x, y = rng.uniform(-6, 6, 2)
        w = tuple(rng.normal(0, 1, 3))
        h = tuple(rng.normal(0, 0.4, 3))
        s = float(rng.choice([1.0, -1.5, 2.0]))
        u_max, sigma = bound(x, y, tuple(R.ravel()), w, h, 0.5, 3.0, s)
        binds.add("floor" if u_max == 0.05 else "load" if u_max < 3.0 / (3 * 1.135) else "momentum")
        got = los_momentum(x, y, tuple(R.ravel()), w, h, r, m, *J, 0.5, 3.0, s=s)
        p_max = 2 * u_max / sigma
        want = line_of_sight(x, y, tuple(R.ravel()), w, r, m, *J, s, sigma, 8.0, u_max, 1.0, 1 / p_max ** 2)
        np.testing.assert_allclose(got, want, rtol=1e-7, atol=1e-9)
    assert {"floor", "load"} <= binds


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
    and neither saturates a motor (los-budget: a motor at its limit in every sample)."""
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
        assert wheel_checks.assess(tr)["saturated_fraction"] < 0.05
    old = ideal.simulate(s.replace(**{"controller.law": "los-budget"}), "rolling")
    assert wheel_checks.assess(old)["saturated_fraction"] > 0.9
