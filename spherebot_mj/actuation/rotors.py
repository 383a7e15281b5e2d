"""The rotors' share of a wheeled robot's inertia: plain formulas on arrays, written once
for the scenario's checks and beliefs and for the wheels' physics (:mod:`.wheels`).

``robot.inertia`` (principal moments (3,), kg m^2, body frame) is the robot's with the
rotors locked. Each rotor i sits at the centre on its unit axis a_i (rows of ``axes``,
(k, 3)), with axial inertia I_a and transverse inertia I_t (kg m^2).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def rotor_tensor(a: np.ndarray, axial: float, transverse: float) -> np.ndarray:
    """(3, 3) kg m^2: one rotor's inertia about the centre, body frame, for its unit axis a."""
    return transverse * (np.eye(3) - np.outer(a, a)) + axial * np.outer(a, a)


def shell_tensor(inertia: Sequence[float], axes: np.ndarray, axial: float, transverse: float) -> np.ndarray:
    """(3, 3) kg m^2: the shell's own inertia, diag(``inertia``) less every rotor's
    (:func:`rotor_tensor`): what the shell's body holds in a model with rotor bodies."""
    return np.diag(inertia) - sum(rotor_tensor(a, axial, transverse) for a in axes)


def free_tensor(inertia: Sequence[float], axes: np.ndarray, axial: float) -> np.ndarray:
    """(3, 3) kg m^2: I_c = diag(``inertia``) - sum_i I_a a_i a_i^T, the shell with the rotors
    free about their axes: what the shell's angular acceleration sees (the rotors'
    transverse inertia and mass move with it; their axial inertia does not)."""
    return np.diag(inertia) - axial * sum(np.outer(a, a) for a in axes)
