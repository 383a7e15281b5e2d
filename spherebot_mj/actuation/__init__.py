"""Actuation: where the torque comes from. One module per kind of actuator, each with what
the rest of the package needs of it, so that a new actuator (a pendulum drive, say) touches
this folder and no law:

* :mod:`.body_torque` (``[actuators] kind = "body-torque"``, the default): three motors
  applying a torque to the shell about its body axes, from nowhere (the paper's robot);
* :mod:`.wheels` (``kind = "wheels"``): reaction wheels inside the shell, driven by DC
  motors that push against them (:mod:`.wheels_math` is their arithmetic).

Each is a module with the functions of :class:`.kind.Actuation` (a ``typing.Protocol``, which
the type checker holds each module to), and its compiled drive is a :class:`.kind.Plan`. Each
gives: the MJCF parts (:func:`build`, through ``MjSpec``), the sizes of the MuJoCo
state (:func:`sizes`), the data its drive reads from the model's numeric field
(:func:`data`), the initial state of its own joints (:func:`initial`), and, for the
idealized models, their extra state and terms. Laws keep their contract either way: they
return the body torque they want, and the actuation realizes it as well as it can.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import body_torque, wheels
from .kind import Actuation, Plan

if TYPE_CHECKING:
    from ..scenario import Scenario

__all__ = ["KINDS", "Actuation", "Plan", "of"]

KINDS: dict[str, Actuation] = {"body-torque": body_torque, "wheels": wheels}


def of(scenario: Scenario) -> Actuation:
    """The actuation module of ``scenario`` (``actuators.kind``)."""
    return KINDS[scenario.actuators.kind]
