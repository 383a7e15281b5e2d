"""User laws with state for the tests, loaded as a user's file would be
(``law = "…/state_laws.py:name"``)."""

from pathlib import Path

import spherebot_mj

HERE = Path(__file__).resolve()
_CALLS = []


def spec(name):
    """The ``controller.law`` value of the law ``name`` of this file."""
    return f"{HERE}:{name}"


@spherebot_mj.law_state(("clock",), initial=(0.5,))
def clock(x, y, R, w, state, speed=1.0):
    """No torque; its state's rate is ``speed``: the state is 0.5 + speed t."""
    return 0.0, 0.0, 0.0, speed


@spherebot_mj.law_state(("ix", "iy"))
def integral_of_position(x, y, R, w, state, kp=0.5):
    """A damped pull home (rolling towards the origin) whose state is the integral of (x, y)."""
    return (-kp * (R[0] * y - R[3] * x) - 0.5 * w[0], -kp * (R[1] * y - R[4] * x) - 0.5 * w[1],
            -0.5 * w[2], x, y)


@spherebot_mj.law_state(("n",))
def hidden(x, y, R, w, state):
    """A law with state that also keeps some of its own: not a pure function of its arguments."""
    _CALLS.append(x)
    return 1e-3 * len(_CALLS), 0.0, 0.0, 0.0


@spherebot_mj.law_state(("h",))
def with_momentum(x, y, R, w, wheel_momentum, state):
    """The state after wheel_momentum: its rate is the momentum's first component."""
    return 0.0, 0.0, 0.0, wheel_momentum[0]
