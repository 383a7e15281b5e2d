"""The motors' work, tallied at the physics rate: what the wheels' energy balance compares the
kinetic energy with (:mod:`spherebot_mj.checks.wheels`).

What reaches rotor i is the torque q_i - b W_i (motor torque q_i, bearing friction b, wheel
speed W_i). The integrator does not apply it at one instant: RK4 calls the controller at its
four stages (t, t + h/2, t + h/2, t + h) and advances the velocities by h (a1 + 2 a2 + 2 a3 +
a4) / 6; the other integrators call it once a step, weight h. The tally adds up, step by step,
the impulse the integrator applied to each rotor, J_i = sum_stages weight (q_i - b W_i), and
charges it at the step's mean speed (W_i(t) + W_i(t + h)) / 2. With MuJoCo's mass matrix
constant in these coordinates (the rotors at the centre, the shell's angular velocity in its
own frame), that is the work of the integrator's own update, exactly: T(t + h) - T(t) =
(v(t) + v(t + h))/2 . M (v(t + h) - v(t)). So what the balance leaves is what the physics
leaves (the contact's work, the discrete gyroscopic terms), whatever the law does between two
samples or two stages: a law that jumps at every call included, where a quadrature of the
recorded samples can only guess (:func:`~spherebot_mj.checks.wheels.assess`).

The tally lives in the last words of a wheeled model's ``d->userdata``, after the motors'
commands, so the compiled callback keeps it in C and the Python callback in the same words
(:func:`tally`), k motors:

    [0] 0: off (the loop's own ``mj_forward`` calls, the batched engine); n > 0: on, n - 1
        controller calls tallied so far        [1] the work of the steps closed (J)
    [2] calls a step (4 for RK4, else 1)       [3:7] each call's weight (s)
    [7:10] the motors' gain, bias and limit (wheels.motors)
    [10:10+k] each rotor's impulse in the open step (N m s)
    [10+k:10+2k] each rotor's speed at the open step's start (rad/s)

A step is closed at the first call of the next (or by :func:`work`, from the state now). The
motor torque is the very arithmetic of MuJoCo's affine actuator
(:func:`~spherebot_mj.actuation.wheels_math.motor`), at the stage's command and speed.
Nothing here writes what the physics reads: a tallied run is bit for bit an untallied one.
"""

from __future__ import annotations

from typing import Any

import mujoco

from ..actuation import wheels
from ..actuation import wheels_math as wm
from ..control.words import NTALLY, NUSERDATA
from ..scenario import Scenario

RK4_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)  # of the step h, stage by stage


def offset(scenario: Scenario) -> int:
    """The tally's first word in userdata, for a wheeled scenario."""
    assert scenario.wheels is not None, "not a wheeled scenario"
    return NUSERDATA + len(scenario.wheels.axes)


def arm(model: mujoco.MjModel, data: mujoco.MjData, scenario: Scenario) -> int:
    """Start the tally at zero work (on); returns its offset in userdata."""
    o = offset(scenario)
    assert model.nuserdata >= o + NTALLY + 2 * len(scenario.wheels.axes)  # type: ignore[union-attr]
    h = model.opt.timestep
    rk4 = model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    weights = [h * c for c in RK4_WEIGHTS] if rk4 else [h, 0.0, 0.0, 0.0]
    gain, bias, limit = wheels.motors(scenario)
    k = len(scenario.wheels.axes)  # type: ignore[union-attr]
    W = data.qvel[6:6 + k].tolist()
    data.userdata[o:o + NTALLY + 2 * k] = [1.0, 0.0, 4.0 if rk4 else 1.0, *weights, gain, bias, limit,
                                           *([0.0] * k), *W]
    return o


class Paused:
    """``with Paused(data, o):`` the controller calls inside (the loop's ``mj_forward``) are not
    steps of the integrator: they are left out of the tally."""

    def __init__(self, data: mujoco.MjData, o: int | None):
        self.data, self.o, self.was = data, o, 0.0

    def __enter__(self) -> None:
        if self.o is not None:
            self.was = float(self.data.userdata[self.o])
            self.data.userdata[self.o] = 0.0

    def __exit__(self, *exc: Any) -> None:
        if self.o is not None:
            self.data.userdata[self.o] = self.was


def work(data: mujoco.MjData, o: int | None) -> float:
    """J: the work tallied up to the state now, the open step closed at it (NaN without a tally)."""
    if o is None:
        return float("nan")
    return float(closed(data.userdata, o, data.qvel))


def closed(u, o, qvel):  # type: ignore[no-untyped-def]
    """:func:`work` on the words ``u`` (userdata) with the tally at ``o`` and the velocities
    ``qvel`` (the wheels' speeds from index 6): plain arithmetic, which the compiled sample
    loop (:mod:`.sample_loop`) runs too."""
    k = (len(u) - o - NTALLY) // 2
    total = u[o + 1]
    for i in range(k):
        total += u[o + 10 + i] * (0.5 * (u[o + 10 + k + i] + qvel[6 + i]))
    return total


def tally(scenario: Scenario) -> Any:
    """``add(d)``: the Python callbacks' tally, after they have written ``d.ctrl``: the same
    arithmetic as the compiled callback's."""
    o = offset(scenario)
    k = len(scenario.wheels.axes)  # type: ignore[union-attr]
    b = scenario.wheels.friction  # type: ignore[union-attr]

    def add(d: mujoco.MjData) -> None:
        u = d.userdata
        n = u[o]
        if n > 0.0:
            W, c = d.qvel[6:6 + k].tolist(), d.ctrl.tolist()
            gain, bias, limit = float(u[o + 7]), float(u[o + 8]), float(u[o + 9])
            j = int(n - 1.0) % int(u[o + 2])
            for i in range(k):
                if j == 0:  # a step begins: the last one's work, its impulse on its mean speed
                    u[o + 1] += u[o + 10 + i] * (0.5 * (u[o + 10 + k + i] + W[i]))
                    u[o + 10 + i] = 0.0
                    u[o + 10 + k + i] = W[i]
                qi = wm.motor(c[i], W[i], gain, bias, limit)
                u[o + 10 + i] += u[o + 3 + j] * (qi - b * W[i])
            u[o] = n + 1.0

    return add
