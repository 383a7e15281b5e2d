"""Body torques from nowhere (``[actuators] kind = "body-torque"``): three motors on the
shell's centre site, one per body axis, with ``actuators.torque_limit`` as MuJoCo's
ctrlrange. The paper's robot, and every scenario that does not say otherwise."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .kind import BODY, Drive, Momentum, Plan

if TYPE_CHECKING:
    from ..scenario import Scenario

ACTUATORS = ("torque_x", "torque_y", "torque_z")  # in models/spherebot.xml
PLAN = BODY  # what the compiled callback's drive is (control/compiled.py)


def sizes(scenario: Scenario) -> tuple[int, int, int]:
    """(nq, nv, nu) of the MuJoCo model: the free joint, three motors."""
    return 7, 6, 3


def plan(scenario: Scenario) -> Plan:
    """Body torques: the torque is the control."""
    return PLAN


def build(spec: Any, scenario: Scenario) -> None:
    """The shell's inertial and the motors' ctrlrange from the scenario (``MjSpec``)."""
    import mujoco

    rob = scenario.robot
    body = spec.body("spherebot")
    body.mass = rob.mass
    body.inertia = list(rob.inertia)
    limits = scenario.actuators.torque_limit
    for i, name in enumerate(ACTUATORS):
        act = spec.actuator(name)
        if limits is None:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        else:
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.ctrlrange = [-limits[i], limits[i]]


def data(scenario: Scenario) -> list[float]:
    """Nothing beyond the law's values: the torque is the control."""
    return []


def initial(scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
    """No joints of its own."""
    return np.zeros(0), np.zeros(0)


def drive(scenario: Scenario | None) -> Drive:
    """``drive(t1, t2, t3, qvel, ctrl)``: the Python callbacks' drive, the torque as the control."""

    def apply(t1: float, t2: float, t3: float, qvel: Any, ctrl: Any) -> None:
        ctrl[0], ctrl[1], ctrl[2] = t1, t2, t3

    return apply


def momentum(scenario: Scenario | None) -> Momentum:
    """``momentum(qvel)``: the wheels' momentum a law may ask for: none here (zeros)."""
    return lambda qvel: (0.0, 0.0, 0.0)
