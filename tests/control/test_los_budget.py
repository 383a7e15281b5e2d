"""The line-of-sight law within the actuators' budget: its branch-free arithmetic is the
line-of-sight law with the rolling rate, outer pole and position bound that ``budget`` gives,
whichever bound binds, and through the default wheels it settles where ``los`` loses control."""

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spherebot_mj import scenario
from spherebot_mj.checks import metrics
from spherebot_mj.checks import wheels as wheel_checks
from spherebot_mj.control.los import line_of_sight
from spherebot_mj.control.los_budget import budget, los_budget
from spherebot_mj.sim import ideal

ROBOT = (0.4, 4.0, (0.3, 0.4, 0.5))


def test_the_default_wheels_bind_the_rolling_rate_by_the_torque_of_rolling_while_spinning():
    """0.5 N m and 3 N m s on the paper's robot: u_max = T / (m r^2 |s|) = 0.5 / 0.64 (below the
    momentum bound H / (3 (J + m r^2)) = 0.877), sigma = T / ((J + m r^2) u_max)."""
    b = budget(*ROBOT, 0.5, 3.0)
    assert b["u_max"] == pytest.approx(0.5 / 0.64)
    assert b["sigma"] == pytest.approx(0.5 / (1.14 * 0.5 / 0.64))
    assert b["p_max"] == pytest.approx(2 * b["u_max"] / b["sigma"])
    assert budget(*ROBOT, 0.5, 1.0)["u_max"] == pytest.approx(1.0 / (3 * 1.14))  # the momentum binds
    assert budget(*ROBOT, math.inf, math.inf) == {"u_max": 2.0, "sigma": 1.0, "p_max": 4.0}


@pytest.mark.parametrize("torque, momentum, s, sigma_max", [
    (0.5, 3.0, 1.0, 1.0), (0.5, 1.0, 1.0, 1.0), (20.0, 50.0, -1.5, 0.5), (0.2, 2.25, 0.7, 1.0),
    (math.inf, math.inf, 1.0, 0.8), (math.inf, 3.0, 1.0, 1.0), (5.0, math.inf, 2.0, 1.0),
])
def test_the_branch_free_law_is_line_of_sight_with_the_budgets_numbers(torque, momentum, s, sigma_max):
    r, m, J = ROBOT
    b = budget(r, m, J, torque, momentum, s, sigma_max)
    rng = np.random.default_rng(7)
    for R in Rotation.random(20, random_state=3).as_matrix():
        x, y = rng.uniform(-6, 6, 2)
        w = tuple(rng.normal(0, 1, 3))
        got = los_budget(x, y, tuple(R.ravel()), w, r, m, *J, torque, momentum, s=s, sigma_max=sigma_max)
        want = line_of_sight(x, y, tuple(R.ravel()), w, r, m, *J, s, b["sigma"], 8.0, b["u_max"], 1.0,
                             1.0 / b["p_max"] ** 2)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_through_the_default_wheels_it_settles_where_the_plain_law_loses_control():
    """wheels-los-a in the rolling model with rotors, 60 s: los-budget meets its claims with
    no wheel past 40 % of its no-load speed and a motor at its limit under 10 % of the time
    (measured 28 % and 2.8 %); los, asking for 9 N m of 0.5, saturates throughout and ends
    metres away (measured 19 m in MuJoCo)."""
    s = scenario.load("wheels-los-a")
    tr = ideal.simulate(s, "rolling")
    out = wheel_checks.assess(tr)
    assert metrics.position_error(tr)[-1] < s.checks.position_tolerance
    assert metrics.los_tilt_deg(tr)[-1] < s.checks.los_tolerance_deg
    assert out["checks"]["within_limits"]["holds"] and out["peak_speed_fraction"] < 0.4
    assert out["saturated_fraction"] < 0.1
    plain = ideal.simulate(s.replace(**{"controller.law": "los"}), "rolling")
    assert metrics.position_error(plain)[-1] > 1.0
    assert wheel_checks.assess(plain)["saturated_fraction"] > 0.9
