"""Where the robot believes it is: no-slip odometry, corrected by fixes from outside.

Odometry assumes exactly what the package checks: rolling without slip on a level floor,
so the centre moves at v = r (R w) x e3 (R the estimated attitude, w the estimated body rate,
r the believed radius). Between fixes the belief is the integral of that velocity, so
whatever the ball slides (a wet strip) or creeps (soft contact) is an error it never sees.

A fix is a position measured from outside (motion capture, UWB, a camera): ``sigma`` (m) of
noise, taken at some time and arriving ``latency`` later. The filter is the Kalman filter
of a random walk, one per axis with one variance P (the axes alike): odometry adds
``q^2 dt`` to P (q, m/sqrt(s), how fast odometry is believed to drift), a fix at time t_f
corrects the belief by K (z - p(t_f)), K = P / (P + sigma^2), P <- (1 - K) P, with
p(t_f) the belief at the time the fix was taken (kept in a short history), so a late fix
corrects the error that was there when it was taken.

The filter's state is a float64 array (:data:`SIZE` words and 3 a kept past belief), updated
in place by plain arithmetic, so numba compiles these functions unchanged (the compiled
callback of :mod:`spherebot_mj.control.compiled_sensed` runs them) and a run's state is its own.
"""

from __future__ import annotations

import math

X, Y, P, HEAD, COUNT, KEEP, PAST = 0, 1, 2, 3, 4, 5, 6  # words of the state; PAST: (t, x, y) a row
SIZE = PAST  # the words before the history


def keep(history_s: float, dt: float) -> int:
    """How many past beliefs the history keeps: ``history_s`` (s) of updates ``dt`` (s) apart."""
    return max(2, int(math.ceil(history_s / dt)) + 2)


def velocity(R: tuple[float, ...], w: tuple[float, float, float], radius: float) -> tuple[float, float]:
    """(vx, vy), m/s: the centre's velocity if the ball rolls without slip on a level floor,
    from the attitude ``R`` (9, row-major, body to world) and body rate ``w`` (rad/s)."""
    ww1 = R[0] * w[0] + R[1] * w[1] + R[2] * w[2]
    ww2 = R[3] * w[0] + R[4] * w[1] + R[5] * w[2]
    return radius * ww2, -radius * ww1  # r (w_world x e3)


def start(s, x: float, y: float, n: int) -> None:  # type: ignore[no-untyped-def]
    """Set the state ``s`` (at least SIZE + 3 n words) to a belief at (x, y) m, P = 0, with a
    history of ``n`` past beliefs."""
    s[X] = x
    s[Y] = y
    s[P] = 0.0
    s[HEAD] = 0.0
    s[COUNT] = 0.0
    s[KEEP] = n


def predict(s, t: float, vx: float, vy: float, dt: float, q2: float) -> None:  # type: ignore[no-untyped-def]
    """Odometry over ``dt`` (s) ending at time ``t``; ``q2`` (m^2/s) the drift's variance rate."""
    s[X] += vx * dt
    s[Y] += vy * dt
    s[P] += q2 * dt
    n, head, count = int(s[KEEP]), int(s[HEAD]), int(s[COUNT])
    if count < n:
        j = (head + count) % n
        s[COUNT] = count + 1
    else:
        j = head
        s[HEAD] = (head + 1) % n
    s[PAST + 3 * j] = t
    s[PAST + 3 * j + 1] = s[X]
    s[PAST + 3 * j + 2] = s[Y]


def fix(s, t_taken: float, zx: float, zy: float, sigma: float) -> float:  # type: ignore[no-untyped-def]
    """Fuse a fix taken at ``t_taken`` (s): ``(zx, zy)`` m, with noise ``sigma`` (m).
    Returns the gain K used (0: the fix was older than the history, and ignored)."""
    n, head, count = int(s[KEEP]), int(s[HEAD]), int(s[COUNT])
    px, py = s[X], s[Y]
    found = False
    for i in range(count - 1, -1, -1):  # the newest past belief taken at or before the fix
        j = (head + i) % n
        if s[PAST + 3 * j] <= t_taken + 1e-12:
            px, py = s[PAST + 3 * j + 1], s[PAST + 3 * j + 2]
            found = True
            break
    if count > 0 and not found:
        return 0.0
    s2 = sigma * sigma
    K = s[P] / (s[P] + s2) if s[P] + s2 > 0.0 else 1.0
    dx, dy = K * (zx - px), K * (zy - py)
    s[X] += dx
    s[Y] += dy
    for i in range(count):
        j = (head + i) % n
        s[PAST + 3 * j + 1] += dx
        s[PAST + 3 * j + 2] += dy
    s[P] *= 1.0 - K
    return K
