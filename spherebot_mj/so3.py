"""Rotations: SO(3) helpers and quaternion conversions.

Conventions:
  * ``R`` maps body coordinates to world coordinates (columns are the body axes
    in the world frame; rows r1, r2, r3 as in the paper).
  * Quaternions are MuJoCo's order (w, x, y, z) unless a name says ``xyzw``
    (scipy's ``Rotation`` order).
All functions accept a leading batch dimension: ``(..., 3)``, ``(..., 3, 3)``,
``(..., 4)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def hat(v_in: ArrayLike) -> Array:
    """Skew matrix of ``v`` (..., 3) -> (..., 3, 3), with ``hat(a) @ b == a x b``."""
    v: Array = np.asarray(v_in, dtype=float)
    z = np.zeros(v.shape[:-1])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def vee(m_in: ArrayLike) -> Array:
    """Inverse of :func:`hat`: (..., 3, 3) skew matrix -> (..., 3) (skew part only)."""
    m: Array = np.asarray(m_in, dtype=float)
    return 0.5 * np.stack(
        [m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]], -1
    )


def expm(phi_in: ArrayLike) -> Array:
    """Exponential map so(3) -> SO(3) of the rotation vector ``phi`` (..., 3), rad."""
    phi: Array = np.asarray(phi_in, dtype=float)
    theta = np.linalg.norm(phi, axis=-1)[..., None, None]
    k = hat(phi)
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + a * k + b * (k @ k)


def logm(R: ArrayLike) -> Array:
    """Rotation vector (..., 3) of ``R`` (..., 3, 3): the inverse of :func:`expm`."""
    return quat_to_rotvec(quat_from_matrix(R))


def quat_to_rotvec(q_in: ArrayLike) -> Array:
    """Rotation vector (..., 3) of the unit quaternion ``q`` (w, x, y, z), angle in [0, pi]."""
    q: Array = np.asarray(q_in, dtype=float)
    q = q * np.where(q[..., :1] < 0, -1.0, 1.0)
    s = np.linalg.norm(q[..., 1:], axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    scale = np.where(s < 1e-12, 2.0, angle / np.where(s < 1e-12, 1.0, s))
    return q[..., 1:] * scale[..., None]


def quat_to_matrix(q_in: ArrayLike) -> Array:
    """Rotation matrix (..., 3, 3) of the quaternion ``q`` (w, x, y, z); q and -q agree.

    ``q`` is normalized first, so any non-zero quaternion is accepted.
    """
    q: Array = np.asarray(q_in, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def quat_from_matrix(R_in: ArrayLike) -> Array:
    """Unit quaternion (w, x, y, z) with w >= 0 of the rotation ``R`` (..., 3, 3).

    scipy's ``Rotation.from_matrix`` (which is x, y, z, w), reordered: for rotations orthonormal
    to 1e-12 its arithmetic written out in numpy (the largest of the trace and the diagonal
    picks the formula, then the quaternion is normalized), bit for bit the same (tests/test_so3.py)
    without importing ``scipy.spatial`` (a third of a second in every process that builds a
    start); anything else (a matrix to project first, a reflection to refuse) goes to scipy.
    """
    R: Array = np.asarray(R_in, dtype=float)
    m = R.reshape(-1, 3, 3)
    gram = m @ np.swapaxes(m, -1, -2)
    if len(m) and np.all(np.abs(gram - np.eye(3)) <= 1e-12) and np.all(np.linalg.det(m) > 0):
        xyzw = _xyzw_orthonormal(m)
    else:
        from scipy.spatial.transform import Rotation

        xyzw = Rotation.from_matrix(m).as_quat()
    wxyz = xyzw[:, [3, 0, 1, 2]]
    wxyz *= np.where(wxyz[:, :1] < 0, -1.0, 1.0)
    return wxyz.reshape(R.shape[:-2] + (4,))


def _xyzw_orthonormal(m: Array) -> Array:
    """(N, 4) x, y, z, w of the rotations ``m`` (N, 3, 3), as scipy computes them."""
    trace = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    choice = np.argmax(np.stack([m[:, 0, 0], m[:, 1, 1], m[:, 2, 2], trace], axis=-1), axis=-1)[:, None]
    a = [[m[:, i, j] for j in range(3)] for i in range(3)]
    cases = (
        (1 - trace + 2 * a[0][0], a[1][0] + a[0][1], a[2][0] + a[0][2], a[2][1] - a[1][2]),
        (a[1][0] + a[0][1], 1 - trace + 2 * a[1][1], a[2][1] + a[1][2], a[0][2] - a[2][0]),
        (a[2][0] + a[0][2], a[2][1] + a[1][2], 1 - trace + 2 * a[2][2], a[1][0] - a[0][1]),
        (a[2][1] - a[1][2], a[0][2] - a[2][0], a[1][0] - a[0][1], 1 + trace),
    )
    quat = np.empty((len(m), 4))
    for k, case in enumerate(cases):
        quat = np.where(choice == k, np.stack(case, axis=-1), quat)
    return quat / np.linalg.norm(quat, axis=-1, keepdims=True)


def quat_multiply(p_in: ArrayLike, q_in: ArrayLike) -> Array:
    """Hamilton product ``p * q`` of quaternions (w, x, y, z); composes like ``Rp @ Rq``."""
    p: Array = np.asarray(p_in, dtype=float)
    q: Array = np.asarray(q_in, dtype=float)
    pw, pv = p[..., :1], p[..., 1:]
    qw, qv = q[..., :1], q[..., 1:]
    w = pw * qw - np.sum(pv * qv, axis=-1, keepdims=True)
    v = pw * qv + qw * pv + np.cross(pv, qv)
    return np.concatenate([w, v], axis=-1)


def orthonormalize(R: ArrayLike) -> Array:
    """Nearest rotation matrix to ``R`` (..., 3, 3) in the Frobenius norm (polar factor)."""
    u, _, vt = np.linalg.svd(np.asarray(R, dtype=float))
    d = np.sign(np.linalg.det(u @ vt))
    u[..., :, -1] *= d[..., None]
    return u @ vt


def orthogonality_error(R_in: ArrayLike) -> Array:
    """``||R^T R - I||_F`` for each matrix in ``R`` (..., 3, 3)."""
    R: Array = np.asarray(R_in, dtype=float)
    return np.linalg.norm(np.swapaxes(R, -1, -2) @ R - np.eye(3), axis=(-2, -1))


def angle_between(a_in: ArrayLike, b_in: ArrayLike) -> Array:
    """Angle in radians between vectors ``a`` and ``b`` (..., 3), robust near 0 and pi."""
    a: Array = np.asarray(a_in, dtype=float)
    b: Array = np.asarray(b_in, dtype=float)
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def quat_entries(qw, qx, qy, qz):  # type: ignore[no-untyped-def]
    """The nine entries of R (row-major) of a quaternion (w, x, y, z), component-wise.

    Works on floats and on arrays alike (only +, -, *, /), so the single-run MuJoCo
    callback and the batched sweep engine compute bit-identical rotations. The
    quaternion need not be unit: R is that of q / |q|.
    """
    s = 2.0 / (qw * qw + qx * qx + qy * qy + qz * qz)
    return (
        1.0 - s * (qy * qy + qz * qz), s * (qx * qy - qw * qz), s * (qx * qz + qw * qy),
        s * (qx * qy + qw * qz), 1.0 - s * (qx * qx + qz * qz), s * (qy * qz - qw * qx),
        s * (qx * qz - qw * qy), s * (qy * qz + qw * qx), 1.0 - s * (qx * qx + qy * qy),
    )
