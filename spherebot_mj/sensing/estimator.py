"""The built-in estimator of one run: Mahony's attitude filter, then no-slip odometry in the
estimated world frame, fused with fixes.

At every update (``sensing.rate``) it takes the IMU's readings (:mod:`.imu`), updates the
attitude and the gyro bias (:func:`.attitude.mahony`), integrates the odometry velocity of the
corrected body rate (:func:`.position.velocity`, with the radius the controller believes), and
fuses the fixes that arrive then. Both integrals use the trapezoid: the filter is fed the mean of
the interval's two gyro readings, and odometry the mean of its two velocities, so perfect sensors
track the truth to second order in 1 / rate (the rectangle rule of ``ahrs``' filter alone leads
the truth by w dt / 2, first order). It starts where the robot starts, knowing its attitude and
position, with no bias estimate. Its state belongs to one run (one object a run: a batch of
robots would hold one each), and :meth:`belief` is what the law reads.
"""

from __future__ import annotations

from collections import deque
from typing import TYPE_CHECKING

from .. import so3
from . import imu
from .attitude import mahony
from .position import Position, velocity

if TYPE_CHECKING:
    from ..scenario import Scenario


class Estimator:
    """The estimator of one run of ``scenario`` (its [sensing] section)."""

    def __init__(self, scenario: Scenario, q0: tuple[float, float, float, float], x0: float, y0: float):
        se = scenario.sensing
        assert se is not None
        self.dt = 1.0 / se.rate
        self._se = se
        self.radius = scenario.controller.radius or scenario.robot.radius
        self.q = q0
        self.bias = (0.0, 0.0, 0.0)
        self.w = (0.0, 0.0, 0.0)
        self.position = Position(x0, y0, q=se.odometry_drift, dt=self.dt,
                                 history_s=max(se.fix_latency, self.dt) + 2 * self.dt)
        self.gyro = imu.Axis3(density=se.gyro_noise_density, bias=se.gyro_bias, walk=se.gyro_bias_walk,
                              dt=self.dt, seed=se.seed, noise_stream=10, walk_stream=12)
        self.accel = imu.Axis3(density=se.accel_noise_density, bias=se.accel_bias, walk=se.accel_bias_walk,
                               dt=self.dt, seed=se.seed, noise_stream=11, walk_stream=13)
        self._fix_noise = imu.Stream(se.seed, 14, width=2)
        self._dropout = imu.Uniform(se.seed, 15)
        per = round(se.rate / se.fix_rate) if se.fix_rate else 0
        self._fix_every = per
        self._lag = int(round(se.fix_latency / self.dt))
        self._truth: deque[tuple[float, float]] = deque(maxlen=self._lag + 1)
        self._k = 0
        self._g: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the last gyro reading
        self._v: tuple[float, float] = (0.0, 0.0)  # the last odometry velocity
        self.fixes = 0  # fixes fused so far

    def update(self, t: float, gyro_true: list[float], accel_true: list[float],
               true_xy: tuple[float, float]) -> None:
        """One update at time ``t`` (s): the IMU's true rate and specific force (body frame),
        and the true centre (for the fixes from outside, taken ``fix_latency`` ago)."""
        g = self.gyro.read(gyro_true)
        a = self.accel.read(accel_true)
        se = self._se
        if self._k:  # over the interval since the last reading: the mean of its two rates (trapezoid)
            mid = ((g[0] + self._g[0]) * 0.5, (g[1] + self._g[1]) * 0.5, (g[2] + self._g[2]) * 0.5)
            self.q, self.bias = mahony(self.q, self.bias, mid, a, self.dt, se.kp, se.ki)
        self._g = g
        self.w = (g[0] - self.bias[0], g[1] - self.bias[1], g[2] - self.bias[2])
        v = velocity(so3.quat_entries(*self.q), self.w, self.radius)
        if self._k:
            self.position.predict(t, 0.5 * (v[0] + self._v[0]), 0.5 * (v[1] + self._v[1]), self.dt)
        else:
            self.position.predict(t, 0.0, 0.0, 0.0)
        self._v = v
        self._truth.append(true_xy)
        if self._fix_every and self._k % self._fix_every == 0 and self._k >= self._lag:
            n = self._fix_noise.next()
            lost = se.fix_dropout > 0 and self._dropout.next() < se.fix_dropout
            gap = any(t0 <= t <= t1 for t0, t1 in se.fix_gaps)
            if not lost and not gap:
                zx, zy = self._truth[0]
                self.position.fix(t - self._lag * self.dt, zx + se.fix_noise * n[0], zy + se.fix_noise * n[1],
                                  se.fix_noise)
                self.fixes += 1
        self._k += 1

    def belief(self) -> tuple[float, float, tuple[float, ...], tuple[float, float, float]]:
        """(x, y, R (9, row-major), w (body, rad/s)): what the law reads."""
        return self.position.x, self.position.y, so3.quat_entries(*self.q), self.w
