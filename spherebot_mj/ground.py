"""The floor's geometry: a plane through the origin, level or tilted, as plain formulas for
every consumer (the MJCF builder, the idealized models, the measures, the sweep engine).

A slope of angle alpha falling towards the azimuth phi (the downhill direction
d = (cos phi, sin phi, 0), measured from +x towards +y) has the unit normal

    n_p = (sin alpha cos phi, sin alpha sin phi, cos alpha),

and the plane z = -tan(alpha) (d . (x, y)); gravity stays -g e3 (the world's vertical, which
is what a controller's "up" means). On it a ball's centre rests at the distance r from the
plane, its velocity is w x (r n_p) while it rolls (w the spatial angular velocity), and
gravity has the moment -m g r (n_p x e3) about the contact point. A level floor is
``normal(0, phi) = e3`` exactly, so every formula reduces to the level one bit for bit.

Shapes: a leading batch (...,); ``n`` (3,) or (..., 3).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

E3 = (0.0, 0.0, 1.0)


def normal(slope_deg: float, azimuth_deg: float = 0.0) -> tuple[float, float, float]:
    """n_p, the plane's unit normal (world frame), from its slope and downhill azimuth (deg)."""
    if slope_deg == 0.0:
        return E3
    a, p = math.radians(slope_deg), math.radians(azimuth_deg)
    return (math.sin(a) * math.cos(p), math.sin(a) * math.sin(p), math.cos(a))


def downhill(n: ArrayLike) -> NDArray[np.float64]:
    """The unit vector down the slope within the plane (world frame), the projection of -e3:
    n n_z - e3, normalized; 0 on a level floor."""
    n = np.asarray(n, dtype=float)
    d = n * n[..., 2:3] - np.asarray(E3)
    norm = np.linalg.norm(d, axis=-1, keepdims=True)
    return np.divide(d, norm, out=np.zeros_like(d), where=norm > 1e-15)


def height(x: ArrayLike, y: ArrayLike, n: ArrayLike) -> NDArray[np.float64]:
    """z (m) of the plane at (x, y): -(n_x x + n_y y) / n_z."""
    n = np.asarray(n, dtype=float)
    return -(n[..., 0] * np.asarray(x) + n[..., 1] * np.asarray(y)) / n[..., 2]


def in_plane(dxy: ArrayLike, n: ArrayLike) -> NDArray[np.float64]:
    """The displacements (..., 3) within the plane whose horizontal parts are ``dxy``
    (..., 2): (dx, dy, -(n_x dx + n_y dy) / n_z)."""
    dxy = np.asarray(dxy, dtype=float)
    n = np.asarray(n, dtype=float)
    dz = -(n[..., 0] * dxy[..., 0] + n[..., 1] * dxy[..., 1]) / n[..., 2]
    return np.concatenate([dxy, dz[..., None]], axis=-1)


def quat(n: ArrayLike) -> tuple[float, float, float, float]:
    """The rotation (w, x, y, z; MuJoCo's order) taking e3 to ``n`` about the horizontal axis
    e3 x n: how the floor geom is tilted."""
    n1, n2, n3 = (float(v) for v in np.asarray(n, dtype=float))
    s = math.hypot(n1, n2)
    if s == 0.0:
        return (1.0, 0.0, 0.0, 0.0)
    half = 0.5 * math.atan2(s, n3)
    k = math.sin(half) / s  # the axis e3 x n = (-n2, n1, 0), normalized
    return (math.cos(half), -n2 * k, n1 * k, 0.0)


def gravity_moment(R: ArrayLike, n: ArrayLike, weight_lever: float) -> NDArray[np.float64]:
    """Gravity's moment about the contact point in body axes (..., 3), N m:
    -m g r R^T (n_p x e3), with ``weight_lever`` = m g r (N m)."""
    n = np.asarray(n, dtype=float)
    world = -weight_lever * np.stack([n[..., 1], -n[..., 0], np.zeros_like(n[..., 0])], axis=-1)
    return np.einsum("...ji,...j->...i", np.asarray(R, dtype=float), world)


def rolling_terms(R, w, n, r, mgr):  # type: ignore[no-untyped-def]
    """What a slope changes in the rolling model, on floats (the ODE's right-hand side) or
    arrays alike: for the rotation R (nine entries, row-major), the body angular velocity w
    and the plane's normal n (world), the centre's velocity (x', y') = (Omega x r n)_xy
    (Omega = R w), the normal in body axes R^T n, and gravity's moment about the contact
    point in body axes, -m g r R^T (n x e3) (``mgr`` = m g r, N m)."""
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
    w1, w2, w3 = w
    n1, n2, n3 = n
    o1 = r11 * w1 + r12 * w2 + r13 * w3
    o2 = r21 * w1 + r22 * w2 + r23 * w3
    o3 = r31 * w1 + r32 * w2 + r33 * w3
    velocity = (r * (o2 * n3 - o3 * n2), r * (o3 * n1 - o1 * n3))
    body_normal = (r11 * n1 + r21 * n2 + r31 * n3, r12 * n1 + r22 * n2 + r32 * n3,
                   r13 * n1 + r23 * n2 + r33 * n3)
    moment = (-mgr * (r11 * n2 - r21 * n1), -mgr * (r12 * n2 - r22 * n1), -mgr * (r13 * n2 - r23 * n1))
    return velocity, body_normal, moment


def friction_needed(a: ArrayLike, n: ArrayLike, g: float) -> NDArray[np.float64]:
    """mu_required (...,): the friction a ball rolling with centre acceleration ``a`` (..., 3)
    needs on the plane of normal ``n`` under gravity g: the contact force per unit mass is
    a + g e3, its normal part g n_z (a lies in the plane), its tangential part
    a + g (e3 - n_z n)."""
    a = np.asarray(a, dtype=float)
    n = np.asarray(n, dtype=float)
    tangential = a + g * (np.asarray(E3) - n[..., 2:3] * n)
    return np.linalg.norm(tangential, axis=-1) / (g * n[..., 2])


def paper_rest(n: ArrayLike, *, weight_lever: float, radius: float, kp: float, kv: float,
               inertia: float) -> tuple[float, float, float]:
    """Where the paper's law holds a ball on the plane of normal ``n`` (world): (x, y) of the
    centre (m) and the spin c (rad/s) about the normal, exactly, for a ball of equal moments
    ``inertia`` (kg m^2; with unequal ones it creeps around this point on a loop of a few mm).

    At rest the centre is fixed and no-slip lets the ball spin only about the normal,
    Omega = c n. The law's torque in world axes is then constant,
    J/2 e3 x Omega - kp r (x e2 - y e1) - kv (Omega - e3) (its feedforward's J^-1 terms cancel
    for equal moments), and with gravity's moment about the contact point, m g r e3 x n
    (``weight_lever`` = m g r), it must vanish: three linear equations in (x, y, c). Its normal
    part fixes the spin, its part across the slope the distance downhill, its part down the
    slope an offset across it (kv sin(alpha) / (kp r cos(alpha)): the damping's pull towards
    the vertical spin). Linearised (r and J dropped against m g r, cos(alpha) against 1) it is
    the familiar m g sin(alpha) / kp downhill: on 10 deg with kp = 3, 2.271 m against the exact
    2.341 m (in the plane), 0.147 m across."""
    n = np.asarray(n, dtype=float)
    e3 = np.asarray(E3)
    exn = np.cross(e3, n)
    A = np.column_stack([-kp * radius * np.array([0.0, 1.0, 0.0]), kp * radius * np.array([1.0, 0.0, 0.0]),
                         0.5 * inertia * exn - kv * n])
    x, y, c = np.linalg.solve(A, -(kv * e3 + weight_lever * exn))
    return float(x), float(y), float(c)


# --- a level floor's patches and obstacles (MuJoCo's alone; the idealized models roll on the plane)
def friction_at(xy: ArrayLike, patches: tuple, mu: float) -> NDArray[np.float64]:
    """The sliding friction (...,) under the points ``xy`` (..., 2): a patch's where a point lies
    in one (x_min <= x < x_max, y_min <= y < y_max), else ``mu``."""
    xy = np.asarray(xy, dtype=float)
    out = np.full(xy.shape[:-1], float(mu))
    for patch in patches:
        out = np.where(in_patch(xy[..., 0], xy[..., 1], patch), patch[4], out)
    return out


def in_patch(x: Any, y: Any, patch: tuple) -> Any:
    """Whether the points (x, y) (floats or arrays, m) lie in the patch (x_min <= x < x_max,
    y_min <= y < y_max): the rule every consumer of a patch uses."""
    x0, y0, x1, y1 = patch[:4]
    return (x >= x0) & (x < x1) & (y >= y0) & (y < y1)


def box_axes(x: Any, y: Any, box: tuple) -> tuple[Any, Any]:
    """The points (x, y) (floats or arrays, m) in the axes of an obstacle [x, y, length, width,
    height, yaw_deg]: along its length and across it, from its centre."""
    c, s = math.cos(math.radians(box[5])), math.sin(math.radians(box[5]))
    dx, dy = x - box[0], y - box[1]
    return c * dx + s * dy, -s * dx + c * dy


def friction_under(x: float, y: float, patches: tuple, mu: float) -> float:
    """:func:`friction_at` of one point, on floats (called before every physics step): the last
    patch that holds it, as there."""
    for patch in reversed(patches):
        if in_patch(x, y, patch):
            return patch[4]
    return mu


@functools.lru_cache(maxsize=64)
def bumps(amplitude: float, wavelength: float, seed: int,
          extent: float) -> tuple[tuple[float, float, float, float], ...]:
    """Random bumps on the square |x|, |y| <= ``extent`` (m): one on each cell of a grid of
    spacing ``wavelength``, jittered by up to a quarter of it, a smooth spherical cap of height
    h ~ U(amplitude / 4, amplitude) and footprint radius rho = wavelength / 4 (so no two
    overlap), cut from a sphere of radius R = (rho^2 + h^2) / (2 h) whose centre lies R - h
    below the floor. Returns (x, y, h, R) each. A sphere meets a sphere in MuJoCo's exact
    collider (a height field's triangles have edges, and a ball rolling over them loses speed
    at each: ``scripts/study_ground.py``)."""
    rng = np.random.default_rng(seed)
    n = bump_count(wavelength, extent)
    rho = 0.25 * wavelength
    out = []
    for i in range(n):  # the grid centred on the origin, within the square
        for j in range(n):
            x = (i - 0.5 * (n - 1)) * wavelength + rng.uniform(-rho, rho)
            y = (j - 0.5 * (n - 1)) * wavelength + rng.uniform(-rho, rho)
            h = amplitude * rng.uniform(0.25, 1.0)
            out.append((float(x), float(y), float(h), float((rho * rho + h * h) / (2.0 * h))))
    return tuple(out)


def bump_count(wavelength: float, extent: float) -> int:
    """Bumps a side: as many cells of ``wavelength`` as fit across 2 ``extent``."""
    return int(math.floor(2.0 * extent / wavelength + 1e-9))


SINK = 2e-3  # m, how far a resting ball may sink into the floor, for the clearance below


def bump_reach(height: float, bump_radius: float, radius: float) -> float:
    """The horizontal distance (m) from a bump's centre within which a ball of ``radius`` resting
    on the floor touches it: sqrt((R + r + 1 mm)^2 - (R + r - h - SINK)^2), the ball's centre
    taken :data:`SINK` low (it rests a fraction of a millimetre into the floor) and 1 mm to spare."""
    a, b = bump_radius + radius + 1e-3, bump_radius + radius - height - SINK
    return math.sqrt(a * a - b * b)


def climb_friction(height: float, radius: float) -> float:
    """The friction with which a step's edge alone carries a ball tipping over it from rest:
    tan(theta), cos(theta) = (r - h) / r. At the torque threshold the whole weight rests on the
    edge, vertically, theta from the edge's normal. With less the edge slips: the floor's push
    (while the ball still touches it) and the ball's speed can still get it over, so this is the
    static bound, not a sharp one (tests/test_floor.py: 0.7 of it fails at 1.5 times the torque,
    0.9 of it climbs). inf for a step of r or more."""
    if height >= radius:
        return math.inf
    c = (radius - height) / radius
    return math.sqrt(1.0 - c * c) / c


def climb_torque(height: float, radius: float, weight_lever: float, bump_radius: float = 0.0) -> float:
    """The torque (N m) a ball of ``radius`` at rest against a step of ``height`` needs to tip
    over its edge: m g r sin(theta), cos(theta) = (r - h) / r, with ``weight_lever`` = m g r;
    inf for a step of r or more (a wall). Below it the ball stays; above it, given the friction
    at the edge (:func:`climb_friction`), it climbs. A bump (a spherical cap of radius
    ``bump_radius`` R standing h out of the floor), from rest in the crease at its foot:
    cos(theta) = (r + R - h) / (r + R), the angle of the line through both centres (R = 0: the
    step's edge)."""
    if bump_radius == 0.0 and height >= radius:
        return math.inf
    c = (radius + bump_radius - height) / (radius + bump_radius)
    return weight_lever * math.sqrt(1.0 - c * c)
