"""The errors the claims are judged on, as array formulas: one definition for single runs
(:mod:`spherebot_mj.checks.metrics`) and the sweep engine (:mod:`spherebot_mj.sim.engine`),
so a sweep's row equals the metrics of the same run simulated alone, bit for bit.

Shapes: a leading batch (...,); R body-to-world (..., 3, 3), w body frame (..., 3).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import so3

E3 = np.array([0.0, 0.0, 1.0])


def position_error(xy: ArrayLike) -> NDArray[np.float64]:
    """|(x, y)| (...,), m, from centres (..., 2): distance from the target at the origin."""
    return np.linalg.norm(np.asarray(xy, dtype=float), axis=-1)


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
