"""MuJoCo's contact against closed forms, independent of the controller.

Each check uses the scenario's radius, mass, contact and integration settings on a
*uniform solid ball* (I = 2/5 m r^2, for which the textbook answers hold), on the plain floor
(:func:`plain_floor`: the scenario's patches, obstacles, bumps and height field left out):

* ``slide_to_roll``: launched sliding at v0 without spin, friction brakes it until
  it rolls, at v = 5/7 v0, reached at t = 2 v0 / (7 mu g).
* ``incline``: released on a slope of angle theta (gravity tilted, floor flat),
  rolling without slip, after dropping a height h its speed is
  v = sqrt(2 g h / (1 + I / (m r^2))) = sqrt(10/7 g h).
* ``torque_rolling``: from rest, a constant body torque tau about a horizontal
  principal axis rolls it straight with acceleration a = tau r / (I + m r^2).

Each returns a :class:`CheckResult` with measured and predicted values, the error and a
stated tolerance with its verdict: speeds and accelerations within :data:`REL_TOL`
relative (the soft contact lets the ball rest ~0.37 mm into the floor, so it rolls on a
lever shorter by half that: about 4.6e-4 at r = 0.4 m; twice that is allowed), the time to
start rolling within one contact time constant ``solref[0]`` (a soft contact builds up its
friction over that time). No Python callback is involved (controls are constant).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from ..scenario import Scenario
from ..sim.model import BODY, build_spec, rest_height

REL_TOL = 1e-3  # relative, on speeds and accelerations (see the module docstring)


@dataclass(frozen=True)
class CheckResult:
    name: str
    quantity: str
    unit: str
    measured: float
    predicted: float
    formula: str
    tolerance: float = REL_TOL  # relative, or absolute in ``unit`` when ``absolute``
    absolute: bool = False
    why: str = "the ball rolls on a lever shorter by half its penetration into the floor"

    @property
    def relative_error(self) -> float:
        return abs(self.measured - self.predicted) / abs(self.predicted)

    @property
    def error(self) -> float:
        """The error the tolerance applies to: absolute (in ``unit``) or relative."""
        return abs(self.measured - self.predicted) if self.absolute else self.relative_error

    @property
    def holds(self) -> bool:
        return bool(math.isfinite(self.error) and self.error <= self.tolerance)

    def as_dict(self) -> dict:
        return dict(asdict(self), relative_error=self.relative_error, error=self.error,
                    holds=self.holds)


def plain_floor(scenario: Scenario) -> Scenario:
    """``scenario`` on the plain floor: without the patches, obstacles, bumps and height field
    that MuJoCo alone meets (its slope, if any, kept). The closed forms are for a plane of one
    friction, and the incline check's tilted gravity would roll its ball, while it settles, into
    whatever stands on the user's ground."""
    g = scenario.ground
    if not g.patches and not g.shapes:
        return scenario
    flat = dataclasses.replace(g, patches=(), obstacles=(), roughness_amplitude=0.0, heightfield=None,
                               heightfield_size=None)
    return dataclasses.replace(scenario, ground=flat)


def _uniform_ball(scenario: Scenario, gravity: tuple[float, float, float] | None = None):
    scenario = plain_floor(scenario)
    if scenario.wheels is not None:  # the contact's checks are of a solid ball: no rotors inside
        from ..scenario import Actuators

        scenario = dataclasses.replace(scenario, actuators=Actuators(), wheels=None,
                                       initial=dataclasses.replace(scenario.initial, wheel_speeds=None))
    spec = build_spec(scenario)
    m, r = scenario.robot.mass, scenario.robot.radius
    inertia = 0.4 * m * r * r
    spec.body(BODY).inertia = [inertia] * 3
    for act in spec.actuators:
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
    if gravity is not None:
        spec.option.gravity = list(gravity)
    model = spec.compile()
    data = mujoco.MjData(model)
    z = rest_height(model, r)
    data.qpos[:] = [0.0, 0.0, z, 1.0, 0.0, 0.0, 0.0]
    return model, data, inertia


def _contact_lever(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    mujoco.mj_forward(model, data)
    return float(data.qpos[2] - data.contact[0].pos[2]) if data.ncon else float(data.qpos[2])


def slide_to_roll(scenario: Scenario, v0: float = 1.0) -> tuple[CheckResult, CheckResult]:
    """Final rolling speed and the time it is reached, for a ball launched sliding at v0 (m/s)."""
    model, data, _ = _uniform_ball(scenario)
    mu, g = scenario.contact.friction, scenario.simulation.gravity
    t_roll = 2.0 * v0 / (7.0 * mu * g)
    data.qvel[0] = v0
    lever = _contact_lever(model, data)
    # Step until well past t_roll; find when the contact slip v - l w_y first nears zero.
    slip, times = [], []
    timeconst = scenario.contact.solref[0]
    steps = int(math.ceil(max(3.0 * t_roll, t_roll + 10.0 * timeconst) / model.opt.timestep)) + 1
    for _ in range(steps):
        slip.append(data.qvel[0] - lever * data.qvel[4])
        times.append(data.time)
        mujoco.mj_step(model, data)
    slip_arr, t_arr = np.array(slip), np.array(times)
    # Sliding phase: slip falls linearly at 7/2 mu g; interpolate its zero crossing on
    # the straight part (slip above 10 % of v0) to avoid the soft-contact knee.
    sliding = slip_arr > 0.1 * v0
    fit = np.polyfit(t_arr[sliding], slip_arr[sliding], 1)
    measured_t = -fit[1] / fit[0]
    return (
        CheckResult("slide_to_roll", "final speed", "m/s", float(data.qvel[0]), 5.0 / 7.0 * v0,
                    "v = 5/7 v0"),
        CheckResult("slide_to_roll", "time to roll", "s", float(measured_t), t_roll,
                    "t = 2 v0 / (7 mu g)", tolerance=timeconst, absolute=True,
                    why="a soft contact builds up its friction over its time constant solref[0]"),
    )


def incline(scenario: Scenario, angle_deg: float = 10.0, distance: float = 2.0) -> CheckResult:
    """Speed after rolling ``distance`` (m) down a slope of ``angle_deg``, from rest."""
    g = scenario.simulation.gravity
    th = math.radians(angle_deg)
    model, data, inertia = _uniform_ball(scenario, gravity=(g * math.sin(th), 0.0, -g * math.cos(th)))
    m, r = scenario.robot.mass, scenario.robot.radius
    x_prev = 0.0
    while data.qpos[0] < distance:
        x_prev, v_prev = float(data.qpos[0]), float(data.qvel[0])
        mujoco.mj_step(model, data)
    # Interpolate the speed at exactly ``distance`` (speed grows linearly in time).
    x_now, v_now = float(data.qpos[0]), float(data.qvel[0])
    frac = (distance - x_prev) / (x_now - x_prev)
    measured = v_prev + frac * (v_now - v_prev)
    h = distance * math.sin(th)
    predicted = math.sqrt(2.0 * g * h / (1.0 + inertia / (m * r * r)))
    return CheckResult("incline", "speed", "m/s", measured, predicted,
                       "v = sqrt(2 g h / (1 + I / (m r^2)))")


def torque_rolling(scenario: Scenario, tau: float = 0.5, duration: float = 1.0) -> CheckResult:
    """Acceleration of straight rolling from rest under a constant torque about body y."""
    model, data, inertia = _uniform_ball(scenario)
    m, r = scenario.robot.mass, scenario.robot.radius
    data.ctrl[:] = [0.0, tau, 0.0]
    t0 = 0.2 * duration  # skip the start, where the soft contact takes up the load
    while data.time < t0:
        mujoco.mj_step(model, data)
    v0, x = float(data.qvel[0]), float(data.time)
    while data.time < duration:
        mujoco.mj_step(model, data)
    measured = (float(data.qvel[0]) - v0) / (data.time - x)
    predicted = tau * r / (inertia + m * r * r)
    return CheckResult("torque_rolling", "acceleration", "m/s^2", measured, predicted,
                       "a = tau r / (I + m r^2)")


def run_all(scenario: Scenario) -> list[CheckResult]:
    """Every closed-form check with the scenario's contact settings."""
    return [*slide_to_roll(scenario), incline(scenario), torque_rolling(scenario)]

