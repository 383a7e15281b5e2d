"""The interface every kind of actuation keeps (:class:`Actuation`) and the plan of its
drive (:class:`Plan`), which the compiled callback is built for.

A kind is a module of this folder (:mod:`.body_torque`, :mod:`.wheels`) whose functions match
:class:`Actuation`; :data:`spherebot_mj.actuation.KINDS` names them, typed as the Protocol,
so the type checker sees that each module has every function with its signature (mypy checks
a module against a Protocol). A new kind adds a module with these functions and its line in
``KINDS``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal, Protocol

import numpy as np

if TYPE_CHECKING:
    from ..scenario import Scenario

Drive = Callable[[float, float, float, Any, Any], None]  # (t1, t2, t3, qvel, ctrl): ctrl from the torque
Momentum = Callable[[Any], tuple[float, float, float]]  # qvel -> the rotors' momentum a law may read


@dataclass(frozen=True)
class Plan:
    """What the compiled callback's drive is (:mod:`spherebot_mj.control.compiled`): ``kind``
    "body" (the torque is the control: ``motors`` is 3) or "wheels" (``motors`` reaction
    wheels, one hinge and DC motor each). Unpacks as ``kind, motors = plan``."""

    kind: Literal["body", "wheels"]
    motors: int

    def __iter__(self) -> Iterator[Any]:
        return iter((self.kind, self.motors))

    @property
    def wheels(self) -> int:
        """The reaction wheels (0 for body torques)."""
        return self.motors if self.kind == "wheels" else 0


BODY = Plan("body", 3)  # three body torques, the paper's robot


class Actuation(Protocol):
    """What the rest of the package needs of a kind of actuation (see :mod:`spherebot_mj.actuation`)."""

    def sizes(self, scenario: Scenario) -> tuple[int, int, int]:
        """(nq, nv, nu) of the MuJoCo model."""
        ...

    def plan(self, scenario: Scenario) -> Plan:
        """The compiled callback's drive for this scenario."""
        ...

    def build(self, spec: Any, scenario: Scenario) -> None:
        """Its MJCF parts, edited into ``spec`` (``MjSpec``)."""
        ...

    def data(self, scenario: Scenario) -> list[float]:
        """The numbers its drive reads from the model's numeric field, after the law's values."""
        ...

    def initial(self, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
        """The initial qpos and qvel of its own joints."""
        ...

    def drive(self, scenario: Scenario) -> Drive:
        """The Python callbacks' drive: the control from the law's body torque."""
        ...

    def momentum(self, scenario: Scenario) -> Momentum:
        """The rotors' momentum a law may ask for, from qvel."""
        ...
