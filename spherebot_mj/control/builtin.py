"""The built-in laws, declared: each one's function, parameters (with their defaults, units and
checks), the claims it guarantees and a one-line summary. :mod:`.registry` resolves a name to
these, or loads a user's law from a file or module."""

from __future__ import annotations

from typing import Any

from .law import Law, Param
from .los import los_law
from .los_budget import los_budget
from .los_integral import los_integral
from .los_momentum import los_momentum
from .los_slope import los_slope
from .paper import torque_law
from .state import DECLARED

# what the line-of-sight laws believe of the robot, and their loops' gains
_ROBOT = (Param("radius"), Param("mass"), Param("J1"), Param("J2"), Param("J3"))
_SPIN = Param("s", 1.0, "rad/s, spin about the vertical at rest (sign: sense)", nonzero=True)
_DIRECTION = Param("direction", 1.0, "+1: Z_b onto +Z_i; -1: onto -Z_i", choices=(1.0, -1.0))
# what every line-of-sight law claims, and which of its parameters set the spin and Z_b's end
_LOS: dict[str, Any] = {"builtin": True, "spin": "s", "direction": "direction",
        "guarantees": ("position", "spin", "line_of_sight")}
_LOS_LOOP = (Param("sigma", 0.5, "1/s, double pole of the outer loop", positive=True),
             Param("kw", 8.0, "1/s, inner-loop gain on w - w_d", positive=True),
             Param("u_max", 2.0, "rad/s, bound on the commanded rolling rate", positive=True))
# the line-of-sight law within the actuators' budget: what los-budget and los-momentum share
_BUDGETED = (
    Param("torque_budget"), Param("momentum_budget"), _SPIN,
    Param("sigma_max", 1.0, "1/s, the outer loop's fastest double pole", positive=True),
    Param("kw", 8.0, "1/s, inner-loop gain on w - w_d", positive=True), _DIRECTION,
)

# los-integral's state, its names and start, as its @law_state declares them
_INTEGRAL_STATE: tuple[tuple[str, ...], tuple[float, ...]] = getattr(los_integral, DECLARED)

BUILTIN: dict[str, Law] = {
    "paper": Law(
        name="paper", function=torque_law, builtin=True, lyapunov=True,
        summary="the paper's feedforward PD geometric law: position and spin R w -> e3 "
                "(its proof leaves the line of sight free)",
        params=(Param("kp", 5.0, "position gain k_p", positive=True),
                Param("kv", 1.0, "velocity gain k_v", positive=True),
                Param("radius"), Param("J1"), Param("J2"), Param("J3")),
    ),
    "los": Law(
        name="los", function=los_law, **_LOS,
        summary="position, line of sight and spin together: spin s about Z_b, outer loop "
                "with a double pole at -sigma, computed torque on the rolling inertia",
        params=(*_ROBOT,
                _SPIN,
                *_LOS_LOOP,
                _DIRECTION),
    ),
    "los-budget": Law(
        name="los-budget", function=los_budget, **_LOS,
        summary="the line-of-sight law within the actuators' budget: its rolling rate, outer pole "
                "and position bound chosen from their torque and momentum (reaction wheels)",
        params=(*_ROBOT, *_BUDGETED),
    ),
    "los-momentum": Law(
        name="los-momentum", function=los_momentum, **_LOS, uses_momentum=True, bounded_torque=True,
        summary="the line-of-sight law within the wheels' budget from any start: its rolling rate "
                "bounded by what holding the momentum about the contact point costs while spinning",
        params=(*_ROBOT,
                *_BUDGETED,
                Param("load", 0.9, "share of the derated stall torque the steady load may take",
                      positive=True),
                Param("u_min", 0.05, "rad/s, the least bound on the rolling rate", positive=True),
                Param("spin_share", 0.5, "far off, the share of the load that holding M_h may take, "
                      "which sets the spin it travels at", positive=True),
                Param("spin_floor", 0.3, "the least travel spin, a share of s (1: s throughout)",
                      positive=True),
                Param("spin_near", 0.5, "m, the distance within which it spins at s", positive=True),
                Param("steer", 1.0, "far off, the share of its settled offset from the line home "
                      "it corrects", within=(0.0, 1.0))),
    ),
    "los-slope": Law(
        name="los-slope", function=los_slope, **_LOS,
        summary="the line-of-sight law in the frame of the slope it believes (Z_b and the spin along "
                "its normal) with gravity's moment fed forward: it holds the target on a slope",
        params=(*_ROBOT,
                Param("n1"), Param("n2"), Param("gravity"),
                Param("s", 1.0, "rad/s, spin about the normal at rest (sign: sense)", nonzero=True),
                *_LOS_LOOP,
                Param("direction", 1.0, "+1: Z_b onto +n; -1: onto -n", choices=(1.0, -1.0))),
    ),
    "los-integral": Law(
        name="los-integral", function=los_integral, **_LOS, state_names=_INTEGRAL_STATE[0],
        state0=_INTEGRAL_STATE[1],
        summary="the line-of-sight law with integral action on the position error (a law with state): "
                "a triple pole at -sigma; it holds the target on a slope it does not know",
        params=(*_ROBOT,
                _SPIN,
                Param("sigma", 0.5, "1/s, triple pole of the outer loop", positive=True),
                *_LOS_LOOP[1:],
                Param("e_max", 0.5, "m, bound on the position error the integral takes", positive=True),
                _DIRECTION),
    ),
}


__all__ = ["BUILTIN"]
