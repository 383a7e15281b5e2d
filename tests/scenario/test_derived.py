"""What follows from a scenario's sections: the inertia a law acts on, the wheels' starting
momentum, the actuators' budget and the law's values, each against an independent
computation (the wheels' physics, the floor's normal)."""

import math
import warnings

import numpy as np
import pytest

from spherebot_mj import ground, scenario
from spherebot_mj.actuation import wheels
from spherebot_mj.errors import SpherebotWarning

AXES = [[1.0, 0.2, 0.0], [0.0, 1.0, 0.3], [0.1, 0.0, 1.0], [1.0, 1.0, 1.0]]


def _quiet(name, **changes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)  # tilted axes warn (products of inertia)
        return scenario.load(name).replace(**changes)


@pytest.mark.parametrize("changes", [{}, {"wheels.axes": AXES}])
def test_the_law_believes_the_diagonal_of_the_wheels_free_inertia(changes):
    s = _quiet("wheels-los-a", **changes)
    assert s.plant_inertia == tuple(float(v) for v in np.diag(wheels.free_inertia(s)))  # one formula
    assert s.law_values[2:5] == s.plant_inertia  # J1, J2, J3 of los-budget
    # each axis loses I_a times the squares of the unit axes' components along it
    A = np.array(s.wheels.axes)
    expect = np.array(s.robot.inertia) - s.wheels.inertia[0] * (A * A).sum(axis=0)
    np.testing.assert_allclose(s.plant_inertia, expect, rtol=1e-15)
    assert scenario.load("paper-a").plant_inertia == scenario.load("paper-a").robot.inertia


def test_the_starting_momentum_is_the_wheels_momentum_at_the_start():
    s = _quiet("wheels-los-a", **{"wheels.axes": AXES, "initial.wheel_speeds": [30.0, -12.0, 4.0, 7.5],
                                 "initial.angular_velocity": [0.4, -0.2, 1.1]})
    h = wheels.momentum_vector(np.array(s.initial.angular_velocity), np.array(s.initial.wheel_speeds), s)
    np.testing.assert_allclose(s.initial_momentum, h, rtol=1e-14, atol=1e-18)
    assert np.linalg.norm(h) > 0.01  # not a trivial zero
    assert scenario.load("paper-a").initial_momentum == (0.0, 0.0, 0.0)


def test_the_budget_is_the_wheels_or_the_smallest_torque_limit():
    s = _quiet("wheels-los-a", **{"wheels.max_torque": 0.7, "wheels.max_speed": 450.0})
    assert s.actuator_budget == {"torque_budget": 0.7, "momentum_budget": wheels.momentum_capacity(s)}
    limited = scenario.load("paper-a").replace(**{"actuators.torque_limit": [0.9, 0.4, 0.6]})
    assert limited.actuator_budget == {"torque_budget": 0.4, "momentum_budget": math.inf}
    assert scenario.load("paper-a").actuator_budget["torque_budget"] == math.inf


def test_a_believed_floor_overrides_the_true_normal_and_nothing_else():
    s = scenario.load("slope-los-slope-a")  # the floor: 5 deg, azimuth 0
    names = [p.name for p in s.law.params]
    i1, i2 = names.index("n1"), names.index("n2")
    n = s.ground.normal
    assert (s.law_values[i1], s.law_values[i2]) == (n[0], n[1]) and n[0] > 0.05
    b = s.replace(**{"controller.slope_deg": 4.0, "controller.slope_azimuth_deg": 30.0})
    believed = ground.normal(4.0, 30.0)
    assert (b.law_values[i1], b.law_values[i2]) == (believed[0], believed[1])
    rest = [k for k in range(len(names)) if k not in (i1, i2)]
    assert [b.law_values[k] for k in rest] == [s.law_values[k] for k in rest]
    # one of the two given: the other is the floor's
    only = s.replace(**{"controller.slope_deg": 4.0})
    half = ground.normal(4.0, s.ground.slope_azimuth_deg)
    assert (only.law_values[i1], only.law_values[i2]) == (half[0], half[1])


def test_the_bumps_kept_are_clear_of_the_start_and_the_target():
    rough = scenario.load("rough-paper-a")
    x, y = rough.ground.bumps()[40][:2]
    s = rough.replace(**{"initial.position": [x, y]})  # start on a bump: it (at least) goes
    r, (x0, y0) = s.robot.radius, s.initial.position
    kept = set(s.bumps)
    all_bumps = s.ground.bumps()
    assert 0 < len(kept) < len(all_bumps)  # some dropped, some kept
    for x, y, h, R in all_bumps:
        clear = min(math.hypot(x - x0, y - y0), math.hypot(x, y)) >= ground.bump_reach(h, R, r)
        assert ((x, y, h, R) in kept) == clear
