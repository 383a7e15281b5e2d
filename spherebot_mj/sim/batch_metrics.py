"""The per-sample metrics of a batch, from the robots' states, without per-robot MjData.

The single run's formulas (:mod:`spherebot_mj.measures`), on arrays over the robots. The
contact force is m (a - g) (actuators apply pure torques), so friction utilization is
|a_xy| / (mu (a_z + g)) with a the centre's acceleration; the slip is that of the shell's
material point at MuJoCo's sphere-plane contact point, midway into the overlap. Both batched
engines (:mod:`.engine`, :mod:`.mjx_engine`) compute their metrics here.
"""

from __future__ import annotations

import numpy as np

from .. import measures, so3


def sample_metrics(q: np.ndarray, v: np.ndarray, acc: np.ndarray, *, radius: np.ndarray,
                   mu: np.ndarray, g: np.ndarray, spin_rate: np.ndarray,
                   normal: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The per-sample metrics of a batch, arrays (..., N) over N robots, from qpos (..., N, 7),
    qvel (..., N, 6) and the centre's acceleration (..., N, 3) m/s^2; ``radius`` (m), ``mu``,
    ``g`` (m/s^2) and ``spin_rate`` (rad/s) are (N,), ``normal`` (N, 3) the floors' normals
    (None: every floor level). The single run's formulas (:mod:`spherebot_mj.measures`); slip
    (m/s) and friction utilization from the state and the acceleration (see the module's
    docstring), NaN where the ball is off the floor; the ``penetration`` into the floor (m, 0 off
    it) and the contact's ``normal_force_over_weight`` (the centre's acceleration and gravity:
    all the external force but gravity is the contact's; 0 off the floor), which a single run
    reads from MuJoCo's contacts (:mod:`.diagnostics`)."""
    R = so3.quat_to_matrix(q[..., 3:7])  # as the trajectory of a single run has it
    spatial = measures.spatial_angular_velocity(R, v[..., 3:6])
    if normal is not None:
        return _sloped_metrics(q, v, acc, R, spatial, radius=radius, mu=mu, g=g, spin_rate=spin_rate,
                               n=normal)
    z = q[..., 2]
    res = {"position_error": measures.position_error(q[..., 0:2]),  # the metrics' formulas
           "spin_error": measures.spin_error(R, v[..., 3:6], spin_rate),
           "los_tilt_deg": measures.los_tilt_deg(R)}
    h = 0.5 * (z + radius)  # centre to MuJoCo's contact point, which is midway in
    sx, sy = v[..., 0] - h * spatial[..., 1], v[..., 1] + h * spatial[..., 0]
    res["slip_speed"] = np.where(z < radius, np.hypot(sx, sy), np.nan)  # NaN: airborne
    normal = acc[..., 2] + g  # per unit mass; <= 0: off the floor, utilization undefined
    res["penetration"] = np.maximum(radius - z, 0.0)
    res["normal_force_over_weight"] = np.where(z < radius, np.maximum(normal, 0.0), 0.0) / g
    normal = np.where((normal > 0) & (z < radius), normal, np.nan)
    res["friction_utilization"] = np.hypot(acc[..., 0], acc[..., 1]) / (mu * normal)
    return res


def _sloped_metrics(q: np.ndarray, v: np.ndarray, acc: np.ndarray, R: np.ndarray, spatial: np.ndarray, *,
                    radius: np.ndarray, mu: np.ndarray, g: np.ndarray, spin_rate: np.ndarray,
                    n: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`sample_metrics` on floors of normals ``n`` (N, 3) through the origin: the same
    formulas with e3 replaced by n (on a level floor they are the level ones)."""
    res = {"position_error": measures.position_error(q[..., 0:2], n),
           "spin_error": measures.spin_error(R, v[..., 3:6], spin_rate),
           "los_tilt_deg": measures.los_tilt_deg(R)}
    d = np.einsum("...i,...i->...", q[..., 0:3], n)  # the centre's distance from the plane
    h = 0.5 * (d + radius)  # centre to MuJoCo's contact point, midway into the overlap
    u = v[..., 0:3] - h[..., None] * np.cross(spatial, n)  # the shell's point there
    u = u - np.einsum("...i,...i->...", u, n)[..., None] * n
    res["slip_speed"] = np.where(d < radius, np.linalg.norm(u, axis=-1), np.nan)
    F = acc + g[:, None] * np.array([0.0, 0.0, 1.0])  # the contact force per unit mass
    fn = np.einsum("...i,...i->...", F, n)
    ft = np.linalg.norm(F - fn[..., None] * n, axis=-1)
    res["penetration"] = np.maximum(radius - d, 0.0)
    res["normal_force_over_weight"] = np.where(d < radius, np.maximum(fn, 0.0), 0.0) / g
    fn = np.where((fn > 0) & (d < radius), fn, np.nan)
    res["friction_utilization"] = ft / (mu * fn)
    return res
