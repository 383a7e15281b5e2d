"""The single run's ``mjcb_control`` callback in Python, where the compiled one does not apply
(a controller rate or noise, a law numba cannot compile, ``use_compiled=False``).

It evaluates the law on MuJoCo's state and writes the actuators' commands through the
scenario's drive (body torques, or the wheels' motors, whose work it then tallies: :mod:`.work`);
a held controller computes a new torque only at the first call of every ``hold``-th step, on
the state it measures (noise included), and holds it between. Used by the single run
(:mod:`.closed_loop`), the viewer and, through :func:`checked`, the batch's estimators.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mujoco

from .. import actuation, so3
from ..actuation import body_torque
from ..control import sensing
from ..control.answer import failure_message, three_torques
from ..control.gains import Gains
from ..errors import LawError
from ..scenario import Scenario
from .work import tally as work_tally


class Clock:
    """Physics steps completed, set by the simulation loop for the held callback."""

    step = 0


def checked(law: Any, name: str) -> Callable[..., Any]:
    """``law`` (a ``Law``) with its output checked: three finite numbers, else
    :class:`LawError` (as is an exception it raises), in the words of
    :func:`~spherebot_mj.control.answer.failure_message`."""

    def run(t: float, x: float, y: float, R: Any, w: Any, values: tuple[float, ...], h: Any) -> Any:
        try:
            out = law(x, y, R, w, values, h)
        except Exception as exc:  # noqa: BLE001 - the law's failure, said as every path says it
            raise LawError(failure_message(name, t, x, y, w, exc=exc)) from exc
        if three_torques(out) is None:
            raise LawError(failure_message(name, t, x, y, w, out=out))
        return out

    return run


def make_callback(
    gains: Gains, *, scenario: Scenario | None = None, clock: Clock | None = None, memory: Any = None,
) -> Callable[..., None]:
    """An ``mjcb_control`` callback evaluating the law of ``gains`` on MuJoCo's state.

    Reads qpos (x, y, z, quaternion w, x, y, z) and qvel (v world, w body) and
    writes ctrl; actuator limits (ctrlrange) are applied by MuJoCo. With a scenario
    whose controller has a rate or noise (see :mod:`spherebot_mj.control.sensing`), a new
    torque is computed only at the first call of every ``hold``-th step (``clock``
    counts steps) and held otherwise. A law with state runs through ``memory`` (the run's
    :class:`~spherebot_mj.control.state.Memory`, advanced once an update).
    """
    law, values = checked(gains.law if memory is None else memory, gains.law.name), gains.values
    if scenario is None:  # the paper's robot: the torque is the control
        drive, momentum = body_torque.drive(None), body_torque.momentum(None)
    else:
        act = actuation.of(scenario)
        drive, momentum = act.drive(scenario), act.momentum(scenario)
    if scenario is not None and scenario.wheels is not None:  # the motors' work, stage by stage
        plain = _make_callback(law, values, scenario, clock, drive, momentum)
        add = work_tally(scenario)

        def tallied(m: mujoco.MjModel, d: mujoco.MjData) -> None:
            plain(m, d)
            add(d)

        return tallied
    return _make_callback(law, values, scenario, clock, drive, momentum)


def _make_callback(law: Any, values: tuple[float, ...], scenario: Scenario | None, clock: Clock | None,
                   drive: Any, momentum: Any) -> Callable[..., None]:
    if scenario is None or not sensing.held(scenario):

        def callback(_m: mujoco.MjModel, d: mujoco.MjData) -> None:
            x, y, _z, qw, qx, qy, qz = d.qpos.tolist()[:7]
            _, _, _, w1, w2, w3 = d.qvel.tolist()[:6]
            t1, t2, t3 = law(d.time, x, y, so3.quat_entries(qw, qx, qy, qz), (w1, w2, w3), values,
                             momentum(d.qvel))
            drive(t1, t2, t3, d.qvel, d.ctrl)

        return callback

    assert clock is not None
    hold = sensing.hold_steps(scenario)
    c = scenario.controller
    sigma = (c.noise_position, c.noise_attitude, c.noise_angular_velocity)
    noise = sensing.Noise(c.noise_seed) if sensing.noisy(scenario) else None
    k_w = len(scenario.wheels.axes) if scenario.wheels is not None else 0
    wheel_noise = (sensing.WheelNoise(c.noise_seed, k_w) if noise is not None and k_w else None)
    last: dict[str, Any] = {"step": -1, "ctrl": None}

    def held_callback(_m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if clock.step % hold == 0 and last["step"] != clock.step:
            x, y, _z, qw, qx, qy, qz = d.qpos.tolist()[:7]
            w = d.qvel.tolist()[3:6]
            q = (qw, qx, qy, qz)
            if noise is not None:
                x, y, q, w = sensing.perturb(x, y, q, w, noise.next().tolist(), sigma)
            W = d.qvel.tolist()[6:]
            if wheel_noise is not None:
                W = [a + c.noise_wheel_speed * b for a, b in zip(W, wheel_noise.next().tolist())]
            measured = [0.0, 0.0, 0.0, *w, *W]  # what the controller measures (noise included)
            t1, t2, t3 = law(d.time, x, y, so3.quat_entries(*q), tuple(w), values, momentum(measured))
            drive(t1, t2, t3, measured, d.ctrl)  # the motors' commands, held until the next update
            last["ctrl"] = d.ctrl.copy()
            last["step"] = clock.step
        d.ctrl[:] = last["ctrl"]

    return held_callback
