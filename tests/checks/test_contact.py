"""MuJoCo's contact against closed forms, with the default contact settings.

Tolerances: the soft contact lets the ball rest ~0.37 mm into the floor, so it
rolls on a lever l = r - penetration/2 instead of r: speeds and accelerations
change by about penetration / (2 r) = 4.6e-4. We allow 1e-3 (about twice that).
The time to start rolling is set by friction, which a soft contact builds up
over its time constant (solref[0] = 20 ms): we allow one time constant.
"""

import pytest

from spherebot_mj import scenario
from spherebot_mj.checks import contact as contact_checks

S = scenario.load("paper-a")


@pytest.mark.parametrize("mu", [1.0, 0.3])
def test_slide_to_roll_ends_at_five_sevenths(mu):
    speed, t_roll = contact_checks.slide_to_roll(S.replace(**{"contact.friction": mu}), v0=1.0)
    assert speed.relative_error < 1e-3, speed
    assert abs(t_roll.measured - t_roll.predicted) < S.contact.solref[0], t_roll
    assert speed.holds and t_roll.holds and t_roll.tolerance == S.contact.solref[0]


def test_incline_speed():
    res = contact_checks.incline(S, angle_deg=10.0, distance=2.0)
    assert res.relative_error < 1e-3, res


def test_torque_driven_rolling_acceleration():
    res = contact_checks.torque_rolling(S, tau=0.5)
    assert res.relative_error < 1e-3, res


def test_checks_fail_when_physics_is_wrong():
    """The same check flags a contact that cannot roll: friction too low for the torque."""
    slippery = S.replace(**{"contact.friction": 0.001})
    res = contact_checks.torque_rolling(slippery, tau=5.0)
    assert res.relative_error > 0.5 and not res.holds  # and the verdict says so
