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


def test_the_checks_run_on_the_plain_floor_whatever_the_ground(tmp_path):
    """The closed forms are for a plane of one friction: on a legal 5 cm ridge (away from the start
    and the target) or a wall, the checks give the plain floor's results, bit for bit (the incline
    check's tilted gravity once rolled its ball, while it settled, up the ridge: validate aborted
    after all its runs, with no report)."""
    import numpy as np

    x = np.linspace(-6, 6, 25)
    X, _ = np.meshgrid(x, x)
    np.save(tmp_path / "ridge.npy", np.exp(-((X - 2.0) / 0.6) ** 2))
    plain = [c.measured for c in contact_checks.run_all(S)]
    for over in ({"ground.heightfield": str(tmp_path / "ridge.npy"), "ground.heightfield_size": [6, 6, 0.05]},
                 {"ground.obstacles": [[1.5, 0.0, 0.2, 4.0, 0.5, 0.0]],
                  "ground.patches": [[-1.0, -1.0, 9.0, 1.0, 0.05]]}):
        got = contact_checks.run_all(S.replace(**over))
        assert [c.measured for c in got] == plain and all(c.holds for c in got)
