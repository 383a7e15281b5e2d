"""The attitude filter: Mahony's explicit complementary filter with gyro-bias estimation.

One update, in plain arithmetic (floats; numba compiles it unchanged), of the estimated
attitude q (MuJoCo's order w, x, y, z; body to world) and gyro bias b (rad/s, body frame),
from one gyro reading g (rad/s, body) and one accelerometer reading a (m/s^2, body; the
specific force, +g up at rest) over dt (s)::

    v = R(q)^T e3                      # where the filter believes "up" lies, in the body
    e = (a / |a|) x v                  # the error the accelerometer sees (0 when it agrees)
    b <- b - ki e dt                   # bias: the integral of the error
    W = g - b + kp e                   # the corrected rate
    q <- q + dt q (0, W) / 2;  q <- q / |q|

This is the update of Mahony, Hamel and Pflimlin (IEEE TAC 53(5), 2008, eqs. 32 and 48),
as ``ahrs.filters.Mahony.updateIMU`` writes it (tests/sensing/test_attitude.py checks the two
agree on a recorded IMU stream). With |a| = 0 (free fall, or no reading yet) only the gyro
is integrated. An accelerometer in a rolling, accelerating ball measures a - g, not gravity
alone, so kp trades the gyro's drift against that error: see docs/sensing.md.
"""

from __future__ import annotations

import math


def mahony(q: tuple[float, float, float, float], b: tuple[float, float, float],
           g: tuple[float, float, float], a: tuple[float, float, float], dt: float, kp: float,
           ki: float) -> tuple[tuple[float, float, float, float], tuple[float, float, float]]:
    """One update: the new (q, b) from gyro ``g`` and accelerometer ``a`` over ``dt``."""
    qw, qx, qy, qz = q
    b1, b2, b3 = b
    W1, W2, W3 = g
    an = math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    if an > 0.0:
        n = qw * qw + qx * qx + qy * qy + qz * qz  # R of q / |q|: third row of R, i.e. R^T e3
        v1 = 2.0 * (qx * qz - qw * qy) / n
        v2 = 2.0 * (qy * qz + qw * qx) / n
        v3 = (qw * qw - qx * qx - qy * qy + qz * qz) / n
        a1, a2, a3 = a[0] / an, a[1] / an, a[2] / an
        e1, e2, e3 = a2 * v3 - a3 * v2, a3 * v1 - a1 * v3, a1 * v2 - a2 * v1
        b1, b2, b3 = b1 - ki * e1 * dt, b2 - ki * e2 * dt, b3 - ki * e3 * dt
        W1, W2, W3 = W1 - b1 + kp * e1, W2 - b2 + kp * e2, W3 - b3 + kp * e3
    h = 0.5 * dt  # q + dt q (0, W) / 2, the Hamilton product written out
    nw = qw + h * (-qx * W1 - qy * W2 - qz * W3)
    nx = qx + h * (qw * W1 + qy * W3 - qz * W2)
    ny = qy + h * (qw * W2 - qx * W3 + qz * W1)
    nz = qz + h * (qw * W3 + qx * W2 - qy * W1)
    s = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    return (nw * s, nx * s, ny * s, nz * s), (b1, b2, b3)
