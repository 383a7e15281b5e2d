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
"""

from __future__ import annotations

import math
from collections import deque


def velocity(R: tuple[float, ...], w: tuple[float, float, float], radius: float) -> tuple[float, float]:
    """(vx, vy), m/s: the centre's velocity if the ball rolls without slip on a level floor,
    from the attitude ``R`` (9, row-major, body to world) and body rate ``w`` (rad/s)."""
    ww1 = R[0] * w[0] + R[1] * w[1] + R[2] * w[2]
    ww2 = R[3] * w[0] + R[4] * w[1] + R[5] * w[2]
    return radius * ww2, -radius * ww1  # r (w_world x e3)


class Position:
    """The position belief of one run: odometry steps and fixes (see the module docstring)."""

    def __init__(self, x: float, y: float, *, q: float, sigma0: float = 0.0, history_s: float = 1.0,
                 dt: float = 0.005):
        self.x, self.y = x, y
        self.P = sigma0 * sigma0
        self._q2 = q * q
        keep = max(2, int(math.ceil(history_s / dt)) + 2)
        self._past: deque[tuple[float, float, float]] = deque(maxlen=keep)

    def predict(self, t: float, vx: float, vy: float, dt: float) -> None:
        """Odometry over ``dt`` (s) ending at time ``t``."""
        self.x += vx * dt
        self.y += vy * dt
        self.P += self._q2 * dt
        self._past.append((t, self.x, self.y))

    def fix(self, t_taken: float, zx: float, zy: float, sigma: float) -> float:
        """Fuse a fix taken at ``t_taken`` (s): ``(zx, zy)`` m, with noise ``sigma`` (m).
        Returns the gain K used (0: the fix was older than the history, and ignored)."""
        px, py = self.x, self.y
        past = [p for p in self._past if p[0] <= t_taken + 1e-12]
        if self._past and not past:
            return 0.0
        if past:
            _, px, py = past[-1]
        s2 = sigma * sigma
        K = self.P / (self.P + s2) if self.P + s2 > 0.0 else 1.0
        dx, dy = K * (zx - px), K * (zy - py)
        self.x += dx
        self.y += dy
        self._past = deque(((t, x + dx, y + dy) for t, x, y in self._past), maxlen=self._past.maxlen)
        self.P *= 1.0 - K
        return K
