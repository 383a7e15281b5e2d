"""The errors the claims are judged on, as array formulas: one definition for single runs
(:mod:`spherebot_mj.checks.metrics`) and the sweep engine (:mod:`spherebot_mj.sim.engine`),
so a sweep's row equals the metrics of the same run simulated alone, bit for bit.

Shapes: a leading batch (...,); R body-to-world (..., 3, 3), w body frame (..., 3).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import ground, so3

E3 = np.array([0.0, 0.0, 1.0])


def position_error(xy: ArrayLike, normal: ArrayLike | None = None) -> NDArray[np.float64]:
    """|(x, y)| (...,), m, from centres (..., 2): distance from the target above the origin.
    On a slope of normal n_p (3,) or (..., 3), the distance within the plane the centre rolls
    in, |(dx, dy, dz)| with dz = -(n_x dx + n_y dy) / n_z (:func:`.ground.in_plane`)."""
    if normal is None:
        return np.linalg.norm(np.asarray(xy, dtype=float), axis=-1)
    return np.linalg.norm(ground.in_plane(xy, normal), axis=-1)


def normal_tilt_deg(R: ArrayLike, normal: ArrayLike) -> NDArray[np.float64]:
    """Angle between the line of sight Z_b = R e3 and the floor's normal n_p (...,), degrees:
    on a slope, where a ball spinning about Z_b at rest must point it (no-slip)."""
    n = np.broadcast_to(np.asarray(normal, dtype=float), np.asarray(R).shape[:-1])
    return np.degrees(so3.angle_between(np.asarray(R)[..., :, 2], n))


def spatial_angular_velocity(R: ArrayLike, w: ArrayLike) -> NDArray[np.float64]:
    """R w (..., 3), rad/s, world frame."""
    return np.einsum("...ij,...j->...i", np.asarray(R, dtype=float), np.asarray(w, dtype=float))


def spin_error(R: ArrayLike, w: ArrayLike, spin_rate: ArrayLike = 1.0) -> NDArray[np.float64]:
    """|R w - s e3| (...,), rad/s; ``spin_rate`` s broadcasts against the batch."""
    target = np.asarray(spin_rate, dtype=float)[..., None] * E3
    return np.linalg.norm(spatial_angular_velocity(R, w) - target, axis=-1)


def los_tilt_deg(R: ArrayLike) -> NDArray[np.float64]:
    """Angle between the line of sight Z_b = R e3 and Z_i (...,), degrees, in [0, 180]."""
    return np.degrees(so3.angle_between(np.asarray(R)[..., :, 2], E3))
