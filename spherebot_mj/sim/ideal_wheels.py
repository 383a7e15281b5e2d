"""The idealized models with reaction wheels: the paper's model and exact rolling, the torque
made by rotors inside the shell (:mod:`spherebot_mj.actuation.wheels`).

State: (x, y, R (9), w (3), h (k)), h_i = I_a (a_i . w + W_i) the wheels' absolute axial
momenta. With n = R^T e3 (R^T n_p on a slope of normal n_p, where gravity's moment about the
contact point joins s: :mod:`spherebot_mj.ground`), I_c = I - sum_i I_a a_i a_i^T and m the
rolling mass (0 for the paper's model):

    (I_c + m r^2 (E - n n^T)) w' = s - w x I_c w,   s = -sum_i (q_i - b W_i) a_i - w x h
    h_i' = q_i - b W_i,                              W_i = h_i / I_a - a_i . w

q_i = motor(c_i, W_i) the torque the DC motor delivers for the drive's command c_i
(:func:`~spherebot_mj.actuation.wheels_math.command` and ``motor``: the arithmetic MuJoCo's
callback and actuators run). The solve uses Sherman-Morrison on D = I_c + m r^2 E (constant,
inverted once): M^-1 b = D^-1 b + m r^2 D^-1 n (n . D^-1 b) / (n . D^-1 I_c n), whose
denominator is positive and does not cancel.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .. import ground
from ..actuation import wheels
from ..actuation import wheels_math as wm
from ..control.answer import answered
from ..control.gains import Gains
from ..scenario import Scenario


class Plant:
    """The numbers the wheeled rhs needs, computed once from the scenario."""

    def __init__(self, scenario: Scenario, mass: float):
        w = scenario.wheels
        assert w is not None
        r = scenario.robot.radius
        self.k = len(w.axes)
        self.axes = wheels.axes(scenario)
        self.Ia = w.inertia[0]
        self.b = w.friction
        self.p = [float(v) for v in wheels.data(scenario)]
        self.gain, self.bias, self.limit = wheels.motors(scenario)
        self.Ic = wheels.free_inertia(scenario)
        self.mr2 = mass * r * r
        D = self.Ic + self.mr2 * np.eye(3)
        self.Dinv = np.linalg.inv(D)
        self.G = self.Dinv @ self.Ic  # n . G n = 1 - mr2 n . D^-1 n for |n| = 1
        self.r = r
        # a slope, where the model has mass (rolling: the paper's model knows no gravity)
        self.slope = scenario.ground.tilted if mass > 0 else None
        self.mgr = mass * scenario.simulation.gravity * r

    def momentum(self, w: tuple[float, float, float], W: list[float]) -> tuple[float, float, float]:
        """h (3), N m s, body frame: what a law asking for ``wheel_momentum`` gets."""
        return wm.momentum(w[0], w[1], w[2], W, self.p, self.k)

    def speeds(self, w: tuple[float, float, float], h: list[float]) -> list[float]:
        """W (k), rad/s, relative to the shell."""
        return [h[i] / self.Ia - (self.axes[i, 0] * w[0] + self.axes[i, 1] * w[1] + self.axes[i, 2] * w[2])
                for i in range(self.k)]

    def motors(self, tau: tuple[float, float, float], w: tuple[float, float, float],
               W: list[float], h: tuple[float, float, float]) -> list[float]:
        """q (k), N m: what the motors deliver for the law's body torque ``tau``, the wheels'
        momentum being ``h`` (:meth:`momentum`)."""
        c = [0.0] * self.k
        wm.command_at(tau[0], tau[1], tau[2], w[0], w[1], w[2], W, h[0], h[1], h[2], self.p, self.k, c)
        return [wm.motor(c[i], W[i], self.gain, self.bias, self.limit) for i in range(self.k)]

    def accelerations(self, R: tuple[float, ...], w: tuple[float, float, float], W: list[float],
                      q: list[float], h: tuple[float, float, float]) -> tuple[np.ndarray, list[float]]:
        """(w' (3), h' (k)) for motor torques ``q``, the wheels' momentum being ``h``."""
        w1, w2, w3 = w
        s1, s2, s3 = wm.shell_torque_at(q, w1, w2, w3, W, h[0], h[1], h[2], self.p, self.k)
        c1, c2, c3 = (self.Ic @ np.array(w)).tolist()
        # s - w x I_c w, the cross product written out (numpy's np.cross, bit for bit, without
        # its cost: this runs at every call of the solver)
        b = np.array([s1 - (w2 * c3 - w3 * c2), s2 - (w3 * c1 - w1 * c3), s3 - (w1 * c2 - w2 * c1)])
        if self.slope is None:
            n = np.array(R[6:9])
        else:
            _, nb, g = ground.rolling_terms(R, w, self.slope, self.r, self.mgr)
            n, b = np.array(nb), b + np.array(g)
        Db, Dn = self.Dinv @ b, self.Dinv @ n
        wdot = Db + self.mr2 * Dn * (n @ Db) / (n @ self.G @ n)
        return wdot, [q[i] - self.b * W[i] for i in range(self.k)]


def rhs_factory(scenario: Scenario, mass: float, *, memory: Any = None
                ) -> Callable[[float, np.ndarray], np.ndarray]:
    """f(t, y) on y = (x, y, R row-major (9), w (3), h (k)); a law that fails raises LawError.
    A law with state runs through ``memory`` (``control.state.Memory``, set by the caller)."""
    gains = Gains.from_scenario(scenario)
    law, values, name = memory if memory is not None else gains.law, gains.values, gains.law.name
    plant = Plant(scenario, mass)
    r = scenario.robot.radius

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        v = y.tolist()
        px, py = v[0], v[1]
        R = tuple(v[2:11])
        w = (v[11], v[12], v[13])
        W = plant.speeds(w, v[14:])
        hw = plant.momentum(w, W)
        tau = answered(name, law, t, px, py, R, w, values, hw)
        assert tau is not None  # strict: a failure raised
        q = plant.motors(tau, w, W, hw)
        wdot, hdot = plant.accelerations(R, w, W, q, hw)
        r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
        w1, w2, w3 = w
        if plant.slope is None:
            vx, vy = r * (w1 * r21 + w2 * r22 + w3 * r23), -r * (w1 * r11 + w2 * r12 + w3 * r13)
        else:
            vx, vy = ground.rolling_terms(R, w, plant.slope, r, 0.0)[0]
        return np.array([
            vx, vy,
            r12 * w3 - r13 * w2, r13 * w1 - r11 * w3, r11 * w2 - r12 * w1,
            r22 * w3 - r23 * w2, r23 * w1 - r21 * w3, r21 * w2 - r22 * w1,
            r32 * w3 - r33 * w2, r33 * w1 - r31 * w3, r31 * w2 - r32 * w1,
            *wdot.tolist(), *hdot,
        ])

    return rhs


def initial_state(scenario: Scenario) -> np.ndarray:
    """h (k) at t = 0 from the shell's w(0) and the wheels' speeds W(0)."""
    _, W0 = wheels.initial(scenario)
    return wheels.wheel_momenta(np.array(scenario.initial.angular_velocity, dtype=float), W0, scenario)


def record(scenario: Scenario, mass: float, R: np.ndarray, omega: np.ndarray, h: np.ndarray,
           x: np.ndarray, y: np.ndarray, t: np.ndarray, *, strict: bool, z: np.ndarray | None = None
           ) -> dict[str, Any]:
    """What a wheeled idealized run records at its samples: the law's torque through the
    drive and the motors, the wheels' speeds, what the shell got, and w' (N, ...); a law with
    state reads its state ``z`` (N, n) at each sample."""
    from ..control.state import Memory

    gains = Gains.from_scenario(scenario)
    memory = Memory(gains.law) if gains.law.stateful else None
    law = gains.torque if memory is None else (
        lambda x, y, R, w, h: memory(x, y, R, w, gains.values, h))
    plant = Plant(scenario, mass)
    n = len(t)
    k = plant.k
    W = np.full((n, k), np.nan)
    q = np.full((n, k), np.nan)
    wdot = np.full((n, 3), np.nan)
    for i in range(n):
        w = tuple(omega[i].tolist())
        Wi = plant.speeds(w, h[i].tolist())
        W[i] = Wi
        xi, yi, Ri, hi = float(x[i]), float(y[i]), tuple(R[i].ravel().tolist()), plant.momentum(w, Wi)
        if memory is not None and z is not None:
            memory.z = tuple(z[i].tolist())
        with np.errstate(all="ignore"):  # a failing law's NaN is said by answered, once
            tau = answered(gains.law.name, law, float(t[i]), xi, yi, Ri, w, hi, strict=strict)
        if tau is None:
            continue
        qi = plant.motors(tau, w, Wi, hi)
        q[i] = qi
        wdot[i] = plant.accelerations(Ri, w, Wi, qi, hi)[0]
    torque = wheels.equivalent_torque(omega, W, q, scenario)
    return {"torque": torque, "wheel_speed": W, "motor_torque": q, "angular_acceleration": wdot}
