"""What a controller knows: its gains and the robot parameters it *believes*, and how
they travel inside a MuJoCo model for the compiled callback.

The believed parameters default to the robot's own (``controller.radius`` and
``controller.inertia`` unset); setting them models plant/model mismatch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

# The custom numeric field of the MJCF model that carries the controller's parameters,
# in this order, to the compiled ``mjcb_control`` (:mod:`spherebot_mj.control.compiled`);
# :mod:`spherebot_mj.sim.model` writes it from the scenario.
CONTROLLER = "spherebot_controller"
CONTROLLER_FIELDS = ("kp", "kv", "radius", "J1", "J2", "J3")


@dataclass(frozen=True)
class Gains:
    """What the controller knows: gains and the (believed) robot parameters."""

    kp: Any  # float, or an array (N,) of them for N robots at once (the sweep engine)
    kv: Any
    radius: Any
    inertia: tuple[Any, Any, Any]
    torque_limit: tuple[float, float, float] | None = None

    @classmethod
    def from_scenario(cls, scenario: Any) -> Gains:
        return cls(
            kp=scenario.controller.kp,
            kv=scenario.controller.kv,
            radius=scenario.controller_radius,
            inertia=tuple(scenario.controller_inertia),
            torque_limit=scenario.actuators.torque_limit,
        )

    def numeric(self) -> list[float]:
        """The values of :data:`CONTROLLER_FIELDS`, as the model's custom numeric field holds them."""
        return [self.kp, self.kv, self.radius, *self.inertia]
