"""What the robot's own sensors read: an IMU (gyro, accelerometer) with noise and biases, and
position fixes from outside, each from seeded streams of its own.

The true rates and specific forces come from MuJoCo's ``gyro`` and ``accelerometer`` sensors at
the IMU's site (the mount, in the body). MuJoCo adds no noise (it stopped in 3.1.4), so the
run's sensing buffer adds the errors (:mod:`.buffer`, drawn before the run), with this module's
figures, in the convention of IMU noise models (Kalibr's, for one): a reading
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

GYRO_DENSITY = 0.0028 * math.pi / 180.0  # rad/s/sqrt(Hz)
ACCEL_DENSITY = 70e-6 * 9.80665  # m/s^2/sqrt(Hz)
GYRO_OFFSET = 0.5 * math.pi / 180.0  # rad/s, the datasheet's tolerance (not a default)
ACCEL_OFFSET = 20e-3 * 9.80665  # m/s^2, likewise
