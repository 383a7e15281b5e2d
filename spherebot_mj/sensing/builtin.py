"""The built-in estimator, on the estimator contract: Mahony's attitude filter, then no-slip
odometry in the estimated world frame, fused with fixes.

The contract (see docs/sensing.md): an estimator is three functions over a float64 state
array of its own (``size(keep)`` words; one array a run, so a batch's robots never share one),
written in plain arithmetic so numba compiles them unchanged into the control callback
(:mod:`spherebot_mj.control.compiled_sensed`) and the Python callback runs the same code:

* ``start(state, params, q0, x0, y0)``: the belief at the start (q0 (4,), x0, y0 m);
* ``update(state, params, t, gyro, accel, fix)``: one update at time ``t`` (s) from the
  gyro's reading (3,) rad/s and the accelerometer's (3,) m/s^2 (body frame, the sensors'
  errors included) and ``fix`` (5,): (x, y) m, the time it was taken (s), its noise (m) and
  whether one arrived (1.0) or not (0.0);
* ``belief(state)``: (x, y, qw, qx, qy, qz, w1, w2, w3), what the law reads.

``params`` (:data:`NPARAMS`): the update interval dt (s), the filter's kp (1/s) and ki
(1/s^2), the believed radius (m) and the odometry's drift variance rate q^2 (m^2/s).

At every update it feeds :func:`.attitude.mahony` the mean of the interval's two gyro readings
and integrates the odometry velocity (:func:`.position.velocity`) by the mean of its two values,
so perfect sensors track the truth to second order in 1 / rate (the rectangle rule of ``ahrs``'
filter alone leads the truth by w dt / 2, first order). It starts knowing the robot's attitude
and position, with no bias estimate.
"""

from __future__ import annotations

from ..so3 import quat_entries
from .attitude import mahony
from .position import PAST, X, Y, predict, velocity
from .position import fix as fuse
from .position import start as start_position

DT, KP, KI, RADIUS, Q2 = 0, 1, 2, 3, 4  # params
NPARAMS = 5
Q, B, W, G, V, K, POS = 0, 4, 7, 10, 13, 15, 16  # the state: quaternion, bias, rate, last gyro,
# last odometry velocity, updates so far, then the position filter's state (sensing/position.py)


def size(keep: int) -> int:
    """The state's words, with a position history of ``keep`` past beliefs."""
    return POS + PAST + 3 * keep


def start(state, params, q0, x0: float, y0: float) -> None:  # type: ignore[no-untyped-def]
    for i in range(4):
        state[Q + i] = q0[i]
    for i in range(11):
        state[B + i] = 0.0
    n = (len(state) - POS - PAST) // 3
    start_position(state[POS:], x0, y0, n)


def update(state, params, t: float, gyro, accel, fix) -> None:  # type: ignore[no-untyped-def]
    dt = params[DT]
    g = (gyro[0], gyro[1], gyro[2])
    q = (state[Q], state[Q + 1], state[Q + 2], state[Q + 3])
    b = (state[B], state[B + 1], state[B + 2])
    first = state[K] == 0.0
    if not first:  # over the interval since the last reading: the mean of its two rates (trapezoid)
        mid = ((g[0] + state[G]) * 0.5, (g[1] + state[G + 1]) * 0.5, (g[2] + state[G + 2]) * 0.5)
        q, b = mahony(q, b, mid, (accel[0], accel[1], accel[2]), dt, params[KP], params[KI])
    w = (g[0] - b[0], g[1] - b[1], g[2] - b[2])
    v = velocity(quat_entries(q[0], q[1], q[2], q[3]), w, params[RADIUS])
    s = state[POS:]
    if not first:
        predict(s, t, 0.5 * (v[0] + state[V]), 0.5 * (v[1] + state[V + 1]), dt, params[Q2])
    else:
        predict(s, t, 0.0, 0.0, 0.0, params[Q2])
    for i in range(4):
        state[Q + i] = q[i]
    for i in range(3):
        state[B + i] = b[i]
        state[W + i] = w[i]
        state[G + i] = g[i]
    state[V] = v[0]
    state[V + 1] = v[1]
    if fix[4] != 0.0:
        fuse(s, fix[2], fix[0], fix[1], fix[3])
    state[K] += 1.0


def belief(state):  # type: ignore[no-untyped-def]
    p = POS
    return (state[p + X], state[p + Y], state[Q], state[Q + 1], state[Q + 2],
            state[Q + 3], state[W], state[W + 1], state[W + 2])


def gyro_bias(state):  # type: ignore[no-untyped-def]
    """The bias it estimates (rad/s, body): recorded beside the belief."""
    return state[B], state[B + 1], state[B + 2]
