"""The motors' work, tallied at the physics rate: what the wheels' energy balance compares the
kinetic energy with (:mod:`spherebot_mj.checks.wheels`).

The power that reaches the rotors, sum_i (q_i - b W_i) W_i (motor torque q_i, bearing friction
b, wheel speed W_i), is added up at every call of the controller inside ``mj_step``, with the
weight the integrator gives that call: RK4 calls it at its four stages (t, t + h/2, t + h/2,
t + h) and advances the state by h (k1 + 2 k2 + 2 k3 + k4) / 6, so the stages weigh h/6, h/3,
h/3, h/6; the other integrators call it once a step, weight h. The sum is then the work the
integrator itself applied, whatever the law does between two samples or two stages (a law that
jumps at every call included), where a quadrature of the recorded samples can only guess.

The tally lives in the last :data:`~spherebot_mj.control.compiled.NTALLY` words of a wheeled
model's ``d->userdata``, after the motors' commands, so the compiled callback keeps it in C and
the Python callback in the same words (:func:`tally`):

    [0] 0: off (the loop's own ``mj_forward`` calls, the batched engine); n > 0: on, n - 1
        controller calls tallied so far
    [1] the work so far (J)         [2] calls a step (4 for RK4, else 1)
    [3:7] each call's weight (s)    [7:10] the motors' gain, bias and limit (wheels.motors)

The motor torque is the very arithmetic of MuJoCo's affine actuator
(:func:`~spherebot_mj.actuation.wheels_math.motor`), at the stage's command and speed.
Nothing here writes what the physics reads: a tallied run is bit for bit an untallied one.
"""

from __future__ import annotations

from typing import Any

import mujoco

from ..actuation import wheels
from ..actuation import wheels_math as wm
from ..control.compiled import NTALLY, NUSERDATA
from ..scenario import Scenario

RK4_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)  # of the step h, stage by stage


def offset(scenario: Scenario) -> int:
    """The tally's first word in userdata, for a wheeled scenario."""
    assert scenario.wheels is not None, "not a wheeled scenario"
    return NUSERDATA + len(scenario.wheels.axes)


def arm(model: mujoco.MjModel, data: mujoco.MjData, scenario: Scenario) -> int:
    """Start the tally at zero work (on); returns its offset in userdata."""
    o = offset(scenario)
    assert model.nuserdata >= o + NTALLY
    h = model.opt.timestep
    rk4 = model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    weights = [h * c for c in RK4_WEIGHTS] if rk4 else [h, 0.0, 0.0, 0.0]
    gain, bias, limit = wheels.motors(scenario)
    data.userdata[o:o + NTALLY] = [1.0, 0.0, 4.0 if rk4 else 1.0, *weights, gain, bias, limit]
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
    """J: the work tallied so far (NaN without a tally)."""
    return float(data.userdata[o + 1]) if o is not None else float("nan")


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
            p = 0.0
            for i in range(k):
                p += (wm.motor(c[i], W[i], gain, bias, limit) - b * W[i]) * W[i]
            u[o + 1] += u[o + 3 + int(n - 1.0) % int(u[o + 2])] * p
            u[o] = n + 1.0

    return add
