"""What a frame draws, from a stored run: its state interpolated at the frame times (position
and angular velocity linearly, the quaternion, MuJoCo's (w, x, y, z), by normalized lerp on
one hemisphere), the trail of the centre so far, and the status text's numbers."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .. import so3
from ..sim.trajectory import Trajectory
from .overlay import status_lines, trail_height, trail_path


@dataclass
class Poses:
    """Interpolated states at the frame times. Shapes: (F,), (F, 3), (F, 4) wxyz, (F, 3)."""

    t: np.ndarray
    position: np.ndarray
    quat: np.ndarray
    omega: np.ndarray
    path_t: np.ndarray | None = None  # (V,) s: the simplified path of the centre (trail)
    path: np.ndarray | None = None  # (V, 3) m, TRAIL_Z above the floor
    normal: tuple[float, float, float] = (0.0, 0.0, 1.0)  # the floor's
    spin_rate: float = 1.0  # rad/s about the vertical, what the law claims (the status's spin error)

    @functools.cached_property
    def rotation(self) -> np.ndarray:
        """(F, 3, 3) body-to-world, computed once for all frames."""
        return so3.quat_to_matrix(self.quat)

    def trail(self, k: int) -> np.ndarray:
        """(n, 3) the trail at frame ``k``: the path's vertices so far, then the centre."""
        x, y = self.position[k, 0], self.position[k, 1]
        now = [x, y, float(trail_height(np.array([x, y]), self.normal))]
        if self.path is None or self.path_t is None:
            return np.array([now])
        j = int(np.searchsorted(self.path_t, self.t[k], side="right"))
        return np.vstack([self.path[:j], now])


def poses(tr: Trajectory, times: np.ndarray, *, trail_points: int = 0) -> Poses:
    """The trajectory's state at ``times`` (interpolated between stored samples); with
    ``trail_points``, also its simplified path (:func:`trail_path`)."""
    if "qpos" in tr.extras:
        pos, quat = tr.extras["qpos"][:, 0:3], tr.extras["qpos"][:, 3:7]
    else:
        pos, quat = tr.position, so3.quat_from_matrix(tr.rotation)
    quat = quat.copy()
    for j in range(1, len(quat)):  # one hemisphere, so neighbours interpolate the short way
        if np.dot(quat[j], quat[j - 1]) < 0:
            quat[j] = -quat[j]
    i = np.clip(np.searchsorted(tr.t, times, side="right") - 1, 0, len(tr.t) - 2)
    span = tr.t[i + 1] - tr.t[i]
    a = np.clip((times - tr.t[i]) / span, 0.0, 1.0)[:, None]

    def lerp(x: np.ndarray) -> np.ndarray:
        return (1 - a) * x[i] + a * x[i + 1]

    q = lerp(quat)
    path_t, path = trail_path(tr, trail_points) if trail_points else (None, None)
    return Poses(times, lerp(pos), q / np.linalg.norm(q, axis=1, keepdims=True),
                 lerp(tr.angular_velocity), path_t, path, tr.scenario.ground.normal,
                 tr.scenario.spin_rate)


def status(p: Poses, k: int) -> tuple[float, float, float, float]:
    """Frame ``k``'s time (s), position error (m), line-of-sight tilt (deg), spin error (rad/s:
    |R w - s e3|, s the spin the law claims)."""
    R = p.rotation[k]
    tilt = math.degrees(math.atan2(math.hypot(R[0, 2], R[1, 2]), R[2, 2]))  # Z_b from Z_i
    sx, sy, sz = (R @ p.omega[k]).tolist()
    spin = math.sqrt(sx * sx + sy * sy + (sz - p.spin_rate) ** 2)
    return float(p.t[k]), math.hypot(p.position[k, 0], p.position[k, 1]), tilt, spin


def overlay_text(p: Poses, k: int, label: str, *, layout: str = "wide", columns: int = 200) -> str:
    """The status text of frame ``k`` (lines joined by newlines)."""
    return "\n".join(status_lines(label, *status(p, k), layout=layout, columns=columns))


__all__ = ["Poses", "overlay_text", "poses", "status"]
