"""The paper's feedforward proportional-derivative geometric controller.

    tau = J (f_ff + f_pd)                                  (body frame, N m)
    f_ff = n x w + 1/2 (w x n + J^-1 (w x J n - J w x n)),   n = R^T e3
    f_pd = -J^-1 (kp r R^T (x e2 - y e1) + kv (w - n))

with (x, y) the centre position (m), R the body-to-world rotation, w the body
angular velocity (rad/s), J = diag(J1, J2, J3) and r the parameters the
controller *believes*. Along the paper's model the function

    V = 1/2 e^T J e + 1/2 kp (x^2 + y^2),   e = w - n,

obeys dV/dt = -kv |e|^2 exactly.

The law is written once, in component arithmetic (+, -, *, / only), so that
:func:`torque_law` runs on Python floats (the fast path inside MuJoCo's
``mjcb_control``, where numpy's per-call overhead dominates) and on numpy arrays
of any shape (the batched path) with identical results. No MuJoCo here.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .gains import Gains


def torque_law(x, y, R, w, kp, kv, radius, J1, J2, J3):  # type: ignore[no-untyped-def]
    """The paper's control torque, component-wise: the one copy of the law.

    Args:
      x, y: centre position (m).
      R: nine entries (r11, r12, r13, r21, ..., r33), row-major, body-to-world.
      w: three body angular velocity components (rad/s).
      kp, kv: the gains; radius (m), J1..J3 (kg m^2): what the controller believes.
    Returns:
      (tau1, tau2, tau3), body frame, N m, before actuator limits. Floats in, floats
      out, or arrays elementwise. numba compiles this very function into the C
      callback of :mod:`spherebot_mj.control.compiled`, so it stays plain arithmetic on
      tuples (no attribute access, no numpy calls).
    """
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
    w1, w2, w3 = w
    n1, n2, n3 = r31, r32, r33  # n = R^T e3, the third row of R
    # f_ff = n x w + 1/2 (w x n + J^-1 (w x J n - J w x n))
    Jn1, Jn2, Jn3 = J1 * n1, J2 * n2, J3 * n3
    Jw1, Jw2, Jw3 = J1 * w1, J2 * w2, J3 * w3
    c1 = (w2 * Jn3 - w3 * Jn2) - (Jw2 * n3 - Jw3 * n2)
    c2 = (w3 * Jn1 - w1 * Jn3) - (Jw3 * n1 - Jw1 * n3)
    c3 = (w1 * Jn2 - w2 * Jn1) - (Jw1 * n2 - Jw2 * n1)
    nxw1, nxw2, nxw3 = n2 * w3 - n3 * w2, n3 * w1 - n1 * w3, n1 * w2 - n2 * w1
    ff1 = nxw1 + 0.5 * (-nxw1 + c1 / J1)
    ff2 = nxw2 + 0.5 * (-nxw2 + c2 / J2)
    ff3 = nxw3 + 0.5 * (-nxw3 + c3 / J3)
    # J f_pd = -(kp r R^T (x e2 - y e1) + kv (w - n)); R^T e_i is row i of R.
    g = kp * radius
    p1 = g * (x * r21 - y * r11) + kv * (w1 - n1)
    p2 = g * (x * r22 - y * r12) + kv * (w2 - n2)
    p3 = g * (x * r23 - y * r13) + kv * (w3 - n3)
    return J1 * ff1 - p1, J2 * ff2 - p2, J3 * ff3 - p3


def lyapunov(
    position: ArrayLike, R: ArrayLike, omega: ArrayLike, gains: Gains
) -> NDArray[np.float64]:
    """V = 1/2 e^T J e + 1/2 kp (x^2 + y^2), e = w - R^T e3; shape (...,), J."""
    p = np.asarray(position, dtype=float)
    Rm = np.asarray(R, dtype=float)
    e = np.asarray(omega, dtype=float) - Rm[..., 2, :]
    J = np.array([gains["J1"], gains["J2"], gains["J3"]])
    return 0.5 * np.sum(J * e * e, axis=-1) + 0.5 * gains["kp"] * (p[..., 0] ** 2 + p[..., 1] ** 2)
