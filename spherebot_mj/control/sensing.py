"""What the controller sees: measurement noise and a controller slower than the physics.

Shared by the single-run callback (:mod:`spherebot_mj.sim.closed_loop`) and the batched engine
(:mod:`spherebot_mj.sim.engine`), written in component arithmetic so both compute the
same numbers:

* Zero-order hold: with ``controller.rate`` set (or a law with state, whose state advances
  once an update: :mod:`.state`), a new torque is computed on every
  ``hold`` physics steps (``hold = 1 / (rate * timestep)``) and held in between (also
  through RK4's stages).
* Noise, drawn afresh at every controller update from ``default_rng(noise_seed)`` in
  blocks of :data:`BLOCK` updates (8 standard normals each): position += noise_position
  n[0:2] (m); attitude: q <- q * (1, noise_attitude n[2:5] / 2), a rotation by
  2 atan(|phi| / 2) ~ |phi| about phi in the body frame (no trigonometry, so scalar and
  vectorized paths agree bit for bit); body angular velocity += noise_angular_velocity
  n[5:8] (rad/s).
* Wheel speeds (reaction wheels): += noise_wheel_speed m (rad/s), m the k normals of the
  update drawn from their own stream, ``default_rng([noise_seed, 1])`` (so the draws above
  are those of a robot without wheels). The drive and a law asking for the wheels' momentum
  see the measured speeds.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ..scenario import Scenario

BLOCK = 1024


def hold_steps(s: Scenario) -> int:
    """Physics steps per controller update (1: every step, or every call without a rate); a law
    reading the estimate updates with the estimator, at ``sensing.rate``."""
    c = s.controller
    if estimated(s):
        assert s.sensing is not None
        return int(round(1.0 / (s.sensing.rate * s.simulation.timestep)))
    return 1 if c.rate is None else int(round(1.0 / (c.rate * s.simulation.timestep)))


def held(s: Scenario) -> bool:
    """True when the control is computed once per update and held (rate or noise set, the
    law reads the estimator's belief, or it has state: ``control.state``)."""
    return s.controller.rate is not None or noisy(s) or estimated(s) or s.law.stateful


def estimated(s: Scenario) -> bool:
    """True when the law reads the estimator's belief (``[sensing] state = "estimated"``)."""
    return s.sensing is not None and s.sensing.estimated


def noisy(s: Scenario) -> bool:
    c = s.controller
    return (c.noise_position, c.noise_attitude, c.noise_angular_velocity, c.noise_wheel_speed) != (
        0.0, 0.0, 0.0, 0.0)


class WheelNoise:
    """The wheel-speed noise of one run: :meth:`next` gives the k normals of the next update."""

    def __init__(self, seed: int, k: int):
        self._rng = np.random.default_rng([seed, 1])
        self._k = k
        self._block = np.empty((0, k))
        self._i = 0

    def next(self) -> np.ndarray:
        if self._i == len(self._block):
            self._block, self._i = self._rng.standard_normal((BLOCK, self._k)), 0
        self._i += 1
        return self._block[self._i - 1]


class Noise:
    """The noise sequence of one run: :meth:`next` gives the 8 normals of the next update."""

    def __init__(self, seed: int):
        self._rng = np.random.default_rng(seed)
        self._block = np.empty((0, 8))
        self._i = 0

    def next(self) -> np.ndarray:
        if self._i == len(self._block):
            self._block, self._i = self._rng.standard_normal((BLOCK, 8)), 0
        self._i += 1
        return self._block[self._i - 1]

    def take(self, m: int) -> np.ndarray:
        """(m, 8): the next ``m`` draws, exactly as ``m`` calls of :meth:`next` give them."""
        out = np.empty((m, 8))
        j = 0
        while j < m:
            if self._i == len(self._block):
                self._block, self._i = self._rng.standard_normal((BLOCK, 8)), 0
            c = min(m - j, len(self._block) - self._i)
            out[j:j + c] = self._block[self._i:self._i + c]
            self._i += c
            j += c
        return out


def perturb(x, y, q, w, n, sigma):  # type: ignore[no-untyped-def]
    """(x, y, q (w, x, y, z), w) as measured: the state plus noise ``n`` (8, ...) scaled by
    ``sigma`` = (position, attitude, angular velocity). Floats or arrays, component-wise."""
    sp, sa, sw = sigma
    qw, qx, qy, qz = q
    a, b, c = 0.5 * sa * n[2], 0.5 * sa * n[3], 0.5 * sa * n[4]
    # q * (1, a, b, c): Hamilton product, left unnormalized (R of q / |q| is used downstream)
    q2 = (qw - qx * a - qy * b - qz * c, qw * a + qx + qy * c - qz * b,
          qw * b - qx * c + qy + qz * a, qw * c + qx * b - qy * a + qz)
    return (x + sp * n[0], y + sp * n[1], q2,
            (w[0] + sw * n[5], w[1] + sw * n[6], w[2] + sw * n[7]))
