"""What the robot's own sensors read: an IMU (gyro, accelerometer) with noise and biases, and
position fixes from outside, each from seeded streams of its own.

The true rates and specific forces come from MuJoCo's ``gyro`` and ``accelerometer`` sensors at
the IMU's site (the mount, in the body). MuJoCo adds no noise (it stopped in 3.1.4), so the
errors are added here, in the convention of IMU noise models (Kalibr's, for one): a reading
sampled at f_s = 1/dt carries white noise of standard deviation ``density * sqrt(f_s)`` and a
bias that starts at ``bias`` and walks by ``walk * sqrt(dt)`` a sample.

Defaults: the TDK InvenSense ICM-42688-P, a consumer MEMS IMU, by its datasheet: gyro rate
noise spectral density 0.0028 deg/s/sqrt(Hz) (4.9e-5 rad/s/sqrt(Hz)), zero-rate offset
within +-0.5 deg/s (8.7e-3 rad/s); accelerometer noise spectral density 70 ug/sqrt(Hz)
(6.9e-4 m/s^2/sqrt(Hz)), zero-g offset within +-20 mg. The offsets are tolerances, not values:
the default initial biases are 0, and a scenario sets the ones it studies (imu-los-a sets
the gyro's to that tolerance). The datasheet gives no bias random walk: the default is 0.

Streams (``numpy.random.default_rng([seed, k])``): k = 10 gyro noise, 11 accelerometer noise,
12 gyro bias walk, 13 accelerometer bias walk, 14 fix noise, 15 fix dropouts; adding one
noise leaves the draws of the others as they were.
"""

from __future__ import annotations

import math

import numpy as np

GYRO_DENSITY = 0.0028 * math.pi / 180.0  # rad/s/sqrt(Hz)
ACCEL_DENSITY = 70e-6 * 9.80665  # m/s^2/sqrt(Hz)
GYRO_OFFSET = 0.5 * math.pi / 180.0  # rad/s, the datasheet's tolerance (not a default)
ACCEL_OFFSET = 20e-3 * 9.80665  # m/s^2, likewise
_BLOCK = 1024


class Stream:
    """Standard normals (3 a draw, or ``width``) from ``default_rng([seed, k])``, in blocks."""

    def __init__(self, seed: int, k: int, width: int = 3):
        self._rng = np.random.default_rng([seed, k])
        self._width = width
        self._block = np.empty((0, width))
        self._i = 0

    def next(self) -> list[float]:
        if self._i == len(self._block):
            self._block, self._i = self._rng.standard_normal((_BLOCK, self._width)), 0
        self._i += 1
        return self._block[self._i - 1].tolist()


class Uniform:
    """Uniform numbers in [0, 1) from ``default_rng([seed, k])`` (fix dropouts)."""

    def __init__(self, seed: int, k: int):
        self._rng = np.random.default_rng([seed, k])

    def next(self) -> float:
        return float(self._rng.random())


class Axis3:
    """One three-axis sensor: reading = truth + bias + density sqrt(f_s) n; the bias walks."""

    def __init__(self, *, density: float, bias: tuple[float, float, float], walk: float, dt: float,
                 seed: int, noise_stream: int, walk_stream: int):
        self.bias = list(bias)
        self._sigma = density / math.sqrt(dt)
        self._step = walk * math.sqrt(dt)
        self._noise = Stream(seed, noise_stream) if density > 0 else None
        self._walk = Stream(seed, walk_stream) if walk > 0 else None

    def read(self, truth: list[float]) -> tuple[float, float, float]:
        out = [truth[i] + self.bias[i] for i in range(3)]
        if self._noise is not None:
            n = self._noise.next()
            out = [out[i] + self._sigma * n[i] for i in range(3)]
        if self._walk is not None:
            m = self._walk.next()
            self.bias = [self.bias[i] + self._step * m[i] for i in range(3)]
        return out[0], out[1], out[2]
