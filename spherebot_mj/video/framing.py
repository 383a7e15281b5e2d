"""Cameras that see the whole run: framing the stored path, and projecting world points.

``models/scene.xml`` places the ``top`` and ``overview`` cameras for the paper's start;
a video instead frames what it will show (every stored centre of every model drawn,
the target at the origin, one ball radius and a margin around them), so a start at
(-5, -5) or (8, 8) is on screen from the first frame to the last.

* ``top`` looks straight down from above the middle of the path, high enough that the
  path's box fits the image with the margin on every side.
* ``overview`` looks at the middle of the path from the south-east, 35 degrees above
  the floor, from the nearest distance at which every corner of the path's box (on the
  floor and one ball diameter above it) is in the image, below the status text.

:func:`project` is the pinhole model of MuJoCo's cameras; the tests use it to check
the framing and the floor's scale against rendered pixels.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

MARGIN = 0.12  # of the path's extent, added on every side (plus one ball diameter)
OVERVIEW_FROM = np.array([0.6, -0.8, 0.0])  # horizontal direction, target to camera
OVERVIEW_ELEVATION = math.radians(35.0)


def bounds(paths: list[np.ndarray], radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(lo (2,), hi (2,)) m: the box of the centres in ``paths`` (each (N, >=2)) and the
    origin (the target), grown by one ball diameter and :data:`MARGIN` of its size."""
    xy = np.vstack([p[:, :2] for p in paths] + [np.zeros((1, 2))])
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    grow = 2.0 * radius + MARGIN * max(float(np.max(hi - lo)), 4.0 * radius)
    return lo - grow, hi + grow


def _matrix(eye: np.ndarray, at: np.ndarray) -> np.ndarray:
    """(3, 3) camera-to-world of a camera at ``eye`` looking at ``at``: columns right,
    up, back (MuJoCo cameras look along their -z axis, with +y up in the image)."""
    forward = (at - eye) / np.linalg.norm(at - eye)
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right = right / np.linalg.norm(right)
    return np.column_stack([right, np.cross(right, forward), -forward])


def _look(eye: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of :func:`_matrix`."""
    import mujoco

    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, _matrix(eye, at).ravel())
    return quat


def frame_cameras(model: Any, paths: list[np.ndarray], *, radius: float, aspect: float,
                  reserve_top: float = 0.0) -> None:
    """Point ``model``'s ``top`` and ``overview`` cameras at the whole of ``paths``
    (arrays (N, >=2) of centres, m), for images ``aspect`` = width / height wide whose
    top ``reserve_top`` (a fraction of the height) the status text covers."""
    import mujoco

    lo, hi = bounds(paths, radius)
    mid = 0.5 * (lo + hi)
    half = 0.5 * (hi - lo)
    keep = 1.0 - min(max(reserve_top, 0.0), 0.5)
    top = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "top")
    tan_half = math.tan(math.radians(model.cam_fovy[top]) / 2)
    height = max(half[1] / keep, half[0] / aspect) / tan_half  # camera above the floor, m
    shift = height * tan_half * (1.0 - keep)  # the box's middle to the free band's middle
    model.cam_mode[top] = mujoco.mjtCamLight.mjCAMLIGHT_FIXED
    model.cam_pos[top] = [mid[0], mid[1] + shift, height]
    model.cam_quat[top] = [1.0, 0.0, 0.0, 0.0]  # looking down, image x along world x
    ov = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, "overview")
    tan_half = math.tan(math.radians(model.cam_fovy[ov]) / 2)
    at = np.array([mid[0], mid[1], radius])
    e = math.cos(OVERVIEW_ELEVATION)
    direction = OVERVIEW_FROM * e + np.array([0.0, 0.0, math.sin(OVERVIEW_ELEVATION)])
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                        for z in (0.0, 2.0 * radius)])
    near, far = 0.1, 1e4  # m: the nearest camera that sees all corners (bisection)
    for _ in range(60):
        distance = 0.5 * (near + far)
        eye = at + distance * direction
        local = (corners - eye) @ _matrix(eye, at)
        depth = -local[:, 2]
        fits = bool(np.all(depth > 0)) and (
            np.max(np.abs(local[:, 0]) / depth) <= tan_half * aspect
            and np.max(local[:, 1] / depth) <= tan_half * (2 * keep - 1)
            and np.min(local[:, 1] / depth) >= -tan_half)
        near, far = (near, distance) if fits else (distance, far)
    eye = at + far * direction
    model.cam_mode[ov] = mujoco.mjtCamLight.mjCAMLIGHT_FIXED
    model.cam_pos[ov] = eye
    model.cam_quat[ov] = _look(eye, at)


def project(model: Any, data: Any, camera: str, points: np.ndarray, *, width: int,
            height: int) -> np.ndarray:
    """Pixel coordinates (N, 2) (column, row from the top left) of world ``points``
    (N, 3) m in ``camera``'s image; needs ``mj_camlight`` (or a step) on ``data``.
    Points behind the camera come out as NaN."""
    import mujoco

    cam = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
    pos, mat = data.cam_xpos[cam], data.cam_xmat[cam].reshape(3, 3)
    local = (np.asarray(points, float) - pos) @ mat  # camera frame: x right, y up, -z ahead
    depth = -local[:, 2]
    f = 0.5 * height / math.tan(math.radians(model.cam_fovy[cam]) / 2)  # focal length, px
    with np.errstate(divide="ignore", invalid="ignore"):
        u = 0.5 * width + f * local[:, 0] / depth
        v = 0.5 * height - f * local[:, 1] / depth
    out = np.column_stack([u, v])
    out[depth <= 0] = np.nan
    return out
