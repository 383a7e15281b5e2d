"""What follows from a scenario's sections, computed once here for every consumer (the
MJCF builder, the idealized models, the laws, the checks): the bumps MuJoCo's floor holds,
the inertia a law's torque acts on, the wheels' starting momentum, the actuators' budget and
the law's values. Plain functions of a :class:`~spherebot_mj.scenario.core.Scenario`,
offered there as its properties (whose docstrings say what each means)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import ground
from ..actuation import rotors

if TYPE_CHECKING:
    from .core import Scenario

Bump = tuple[float, float, float, float]


def bumps(scenario: Scenario) -> tuple[Bump, ...]:
    """The ground's bumps (x, y, height, sphere radius; m) clear of a ball resting at the
    start or at the target (the origin)."""
    r = scenario.robot.radius
    x0, y0 = scenario.initial.position
    return tuple((x, y, h, R) for x, y, h, R in scenario.ground.bumps()
                 if min(math.hypot(x - x0, y - y0), math.hypot(x, y)) >= ground.bump_reach(h, R, r))


def plant_inertia(scenario: Scenario) -> tuple[float, float, float]:
    """(J1, J2, J3), kg m^2: ``robot.inertia``, or with wheels the diagonal of the shell's
    inertia with the rotors free (:func:`~spherebot_mj.actuation.rotors.free_tensor`)."""
    w = scenario.wheels
    if w is None:
        return scenario.robot.inertia
    free = rotors.free_tensor(scenario.robot.inertia, np.array(w.axes), w.inertia[0])
    return (float(free[0, 0]), float(free[1, 1]), float(free[2, 2]))


def initial_momentum(scenario: Scenario) -> tuple[float, float, float]:
    """h (3,), N m s, body frame: sum_i I_a (a_i . w(0) + W_i(0)) a_i; zeros without wheels."""
    if scenario.wheels is None:
        return (0.0, 0.0, 0.0)
    A = np.array(scenario.wheels.axes)
    W0 = np.array(scenario.initial.wheel_speeds or [0.0] * len(A))
    h = scenario.wheels.inertia[0] * (A @ np.array(scenario.initial.angular_velocity) + W0) @ A
    return (float(h[0]), float(h[1]), float(h[2]))


def actuator_budget(scenario: Scenario) -> dict[str, float]:
    """``torque_budget`` (N m) and ``momentum_budget`` (N m s) of the actuators."""
    w = scenario.wheels
    if w is not None:
        return {"torque_budget": w.max_torque, "momentum_budget": w.inertia[0] * w.max_speed}
    lim = scenario.actuators.torque_limit
    return {"torque_budget": min(lim) if lim is not None else math.inf, "momentum_budget": math.inf}


def law_values(scenario: Scenario) -> tuple[float, ...]:
    """The law's numbers after ``w``: the robot's own values, overridden by what
    [controller] says the law believes (its radius, mass, inertia, budgets, floor)."""
    c, rob = scenario.controller, scenario.robot
    n = scenario.ground.normal
    robot = {"radius": rob.radius, "mass": rob.mass, **dict(zip(("J1", "J2", "J3"), plant_inertia(scenario))),
             **actuator_budget(scenario), "n1": n[0], "n2": n[1], "gravity": scenario.simulation.gravity}
    given = {k: v for k, v in (("radius", c.radius), ("mass", c.mass), ("torque_budget", c.torque_budget),
                               ("momentum_budget", c.momentum_budget)) if v is not None}
    if c.inertia is not None:
        given.update(zip(("J1", "J2", "J3"), c.inertia))
    if c.slope_deg is not None or c.slope_azimuth_deg is not None:  # a believed floor
        g = scenario.ground
        slope = g.slope_deg if c.slope_deg is None else c.slope_deg
        azimuth = g.slope_azimuth_deg if c.slope_azimuth_deg is None else c.slope_azimuth_deg
        believed = ground.normal(slope, azimuth)
        given.update(n1=believed[0], n2=believed[1])
    return scenario.law.values(c.law_params, given, robot)
