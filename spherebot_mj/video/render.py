"""Record, then render: frames of stored trajectories, at the video frame rate.

Rendering never simulates: it reads poses from a :class:`Trajectory` (MuJoCo's
``qpos``, or an idealized model's position and R), interpolates them at the frame
times (position and angular velocity linearly, the quaternion by normalized lerp;
samples are 10 ms apart by default) and draws them in ``models/scene.xml``.

What a frame shows (colours: :mod:`.palette`, colour-blind safe): the floor's checker
of 1 m squares (a darker line every 2 m), the marked shell, the line of sight Z_b
(vermillion arrow) and the inertial vertical Z_i (black line) through the centre, the
target disc at the origin (bluish green), a trail of the centre's path (blue), a
translucent sky-blue *ghost* ball replaying another model with its own Z_b (reddish
purple), a status text (time, position error, line-of-sight tilt, spin error) and, over
the first seconds, a legend. The ``top`` and ``overview`` cameras frame the whole
stored path (:mod:`.framing`); ``track`` follows the ball.

The OpenGL backend comes from ``MUJOCO_GL``, which this module reads and never sets.
"""

from __future__ import annotations

import functools
import math
import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import so3
from ..errors import SpherebotError
from ..sim.trajectory import Trajectory
from .framing import frame_cameras, project
from .overlay import TRAIL_Z, fit_legend, status_layout, status_lines, trail_path
from .palette import LEGEND_SECONDS, legend
from .scene_overlays import SceneOverlays

OVERLAYS = ("axes", "ghost", "target", "text", "trail")
CAMERAS = ("track", "top", "overview")
GL_HINT = ("set MUJOCO_GL=egl (Debian packages libegl1 and libgl1-mesa-dri) or MUJOCO_GL=osmesa "
           "(Debian package libosmesa6)")


class RenderError(SpherebotError):
    """No OpenGL context, or bad rendering options."""


@dataclass(frozen=True)
class VideoOptions:
    """What to render. Sizes in pixels; ``speed`` is simulated seconds per video second."""

    width: int = 640
    height: int = 480
    fps: float = 30.0
    speed: float = 2.0
    camera: str = "track"
    start: float = 0.0
    end: float | None = None  # default: the end of the run
    overlays: frozenset[str] = field(default_factory=lambda: frozenset(OVERLAYS))
    trail_points: int = 32  # the most vertices of the trail (the path is simplified to fit)
    text_rate: float = 10.0  # Hz of video time: the text is redrawn at this rate, then reused

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not isinstance(v, int) or v < 16 or v % 2:
                raise RenderError(f"--{name} = {v}: must be an even number of pixels >= 16 (H.264)")
        if not self.fps > 0 or not self.speed > 0:
            raise RenderError(f"--fps = {self.fps}, --speed = {self.speed}: both must be > 0")
        if self.camera not in CAMERAS:
            raise RenderError(f"--camera {self.camera!r}: cameras are {', '.join(CAMERAS)}")
        bad = set(self.overlays) - set(OVERLAYS)
        if bad:
            raise RenderError(f"unknown overlay {sorted(bad)[0]!r}: overlays are {', '.join(OVERLAYS)}")


@dataclass
class Poses:
    """Interpolated states at the frame times. Shapes: (F,), (F, 3), (F, 4) wxyz, (F, 3)."""

    t: np.ndarray
    position: np.ndarray
    quat: np.ndarray
    omega: np.ndarray
    path_t: np.ndarray | None = None  # (V,) s: the simplified path of the centre (trail)
    path: np.ndarray | None = None  # (V, 3) m, at TRAIL_Z

    @functools.cached_property
    def rotation(self) -> np.ndarray:
        """(F, 3, 3) body-to-world, computed once for all frames."""
        return so3.quat_to_matrix(self.quat)

    def trail(self, k: int) -> np.ndarray:
        """(n, 3) the trail at frame ``k``: the path's vertices so far, then the centre."""
        now = [self.position[k, 0], self.position[k, 1], TRAIL_Z]
        if self.path is None or self.path_t is None:
            return np.array([now])
        j = int(np.searchsorted(self.path_t, self.t[k], side="right"))
        return np.vstack([self.path[:j], now])


def frame_times(tr: Trajectory, opts: VideoOptions) -> np.ndarray:
    """Simulated time (s) of each video frame: start, start + speed / fps, ... <= end."""
    end = tr.t[-1] if opts.end is None else min(opts.end, tr.t[-1])
    if not tr.t[0] <= opts.start < end:
        raise RenderError(
            f"time span {opts.start:g} .. {end:g} s is empty or outside the run (0 .. {tr.t[-1]:g} s)"
        )
    n = int(np.floor((end - opts.start) * opts.fps / opts.speed + 1e-9)) + 1
    return opts.start + np.arange(n) * opts.speed / opts.fps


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
                 lerp(tr.angular_velocity), path_t, path)


def status(p: Poses, k: int) -> tuple[float, float, float, float]:
    """Frame ``k``'s time (s), position error (m), line-of-sight tilt (deg), spin error (rad/s)."""
    R = p.rotation[k]
    tilt = math.degrees(math.atan2(math.hypot(R[0, 2], R[1, 2]), R[2, 2]))  # Z_b from Z_i
    sx, sy, sz = (R @ p.omega[k]).tolist()
    spin = math.sqrt(sx * sx + sy * sy + (sz - 1.0) ** 2)
    return float(p.t[k]), math.hypot(p.position[k, 0], p.position[k, 1]), tilt, spin


def overlay_text(p: Poses, k: int, label: str, *, layout: str = "wide", columns: int = 200) -> str:
    """The status text of frame ``k`` (lines joined by newlines)."""
    return "\n".join(status_lines(label, *status(p, k), layout=layout, columns=columns))


class FrameRenderer:
    """Draws frames of one scenario's scene; a context manager owning the GL context."""

    def __init__(self, tr: Trajectory, opts: VideoOptions, *, frame: list[np.ndarray] | None = None,
                 ghost: str | None = None, labels: tuple[str, ...] = ("M" * 24,)):
        """``frame``: the paths (N, >=2) m that ``top`` and ``overview`` keep in view
        (default: ``tr``'s); ``ghost``: the ghost's model name, for the legend; ``labels``:
        the panes' labels, which size the band the status text covers."""
        import mujoco

        from ..sim.model import compile_model

        self._mj = mujoco
        self.opts = opts
        self.model = compile_model(tr.scenario)
        self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, opts.width)
        self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, opts.height)
        self.data = mujoco.MjData(self.model)
        self.radius = tr.scenario.robot.radius
        reserve = 0.0
        if "text" in opts.overlays:  # the status text's band: keep the path out of it
            for label in labels:
                p, layout, columns = status_layout(opts.width, opts.height, label)
                lines = status_lines(label, 0.0, 0.0, 0.0, 0.0, layout=layout, columns=columns)
                reserve = max(reserve, p.size_of(lines)[0] / opts.height)
        frame_cameras(self.model, frame if frame is not None else [tr.position],
                      radius=self.radius, aspect=opts.width / opts.height, reserve_top=reserve)
        self._legend = legend(ghost=ghost, overlays=opts.overlays)
        self._legend_frames = int(round(LEGEND_SECONDS * opts.fps))
        self._legend_patch: np.ndarray | None = None
        self.option = mujoco.MjvOption()
        self.option.sitegroup[3] = int("target" in opts.overlays)
        try:
            with warnings.catch_warnings():  # GLFW warns before failing; the error says it all
                warnings.simplefilter("ignore")
                self.renderer = mujoco.Renderer(self.model, opts.height, opts.width)
        except Exception as exc:  # noqa: BLE001 - any GL failure becomes one clear line
            backend = os.environ.get("MUJOCO_GL") or "unset (glfw, needs a display)"
            msg = " ".join(str(exc).split()) or type(exc).__name__
            raise RenderError(
                f"cannot create an OpenGL context (MUJOCO_GL {backend}): {msg}; {GL_HINT}"
            ) from None
        self._px = max(2.0, opts.height / 160)  # line width, pixels
        # per pane (its poses and label): the text patch of its current 1/text_rate bucket
        self._text_cache: dict[tuple[int, str], tuple[int, np.ndarray]] = {}

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def close(self) -> None:
        self.renderer.close()

    def frame(self, p: Poses, k: int, *, ghost: Poses | None = None, label: str = "") -> np.ndarray:
        """The image (height, width, 3) uint8 of frame ``k``."""
        mj, d, ov, r = self._mj, self.data, self.opts.overlays, self.radius
        d.qpos[0:3], d.qpos[3:7] = p.position[k], p.quat[k]
        mj.mj_kinematics(self.model, d)
        mj.mj_comPos(self.model, d)  # the tracking camera follows the subtree centre of mass
        mj.mj_camlight(self.model, d)
        self.renderer.update_scene(d, camera=self.opts.camera, scene_option=self.option)
        c = p.position[k]
        SceneOverlays(self.renderer.scene, radius=r, px=self._px).draw(p, k, ghost=ghost, overlays=ov)
        img = self.renderer.render()
        if "text" in ov:
            every = max(1, int(round(self.opts.fps / self.opts.text_rate)))
            pane = (id(p), label)  # side by side, each pane shows its own model's numbers
            cached = self._text_cache.get(pane)
            if cached is None or cached[0] != k // every:
                painter, layout, columns = status_layout(self.opts.width, self.opts.height, label)
                text = overlay_text(p, k, label, layout=layout, columns=columns)
                cached = self._text_cache[pane] = (k // every, painter.patch(text))
            patch = cached[1]
            h, w = min(patch.shape[0], img.shape[0]), min(patch.shape[1], img.shape[1])
            img[:h, :w] = patch[:h, :w]
        if k < self._legend_frames and self._legend:  # the legend, with or without the text
            self._draw_legend(img, label, c, top=h if "text" in ov else 0)
        return img

    def _draw_legend(self, img: np.ndarray, label: str, centre: np.ndarray, *, top: int) -> None:
        """The legend in a bottom corner of ``img``, the one away from the ball, below ``top`` px."""
        H, W = img.shape[:2]
        if self._legend_patch is None:
            self._legend_patch = fit_legend(status_layout(W, H, label)[0], self._legend, W, H)
        patch = self._legend_patch
        h, w = min(patch.shape[0], H - top), min(patch.shape[1], W)
        if h <= 0:
            return
        u = project(self.model, self.data, self.opts.camera, centre[None], width=W, height=H)[0, 0]
        x = W - w if np.isfinite(u) and u < W / 2 else 0  # the ball on the left: legend right
        img[H - h:, x:x + w] = patch[patch.shape[0] - h:, :w]


def frames(
    tr: Trajectory, opts: VideoOptions, *, ghost: Trajectory | None = None,
    side_by_side: bool = False,
) -> Iterator[np.ndarray]:
    """Yield every frame (height, width or 2 width, 3) uint8 of the video of ``tr``."""
    times = frame_times(tr, opts)
    p = poses(tr, times, trail_points=opts.trail_points if "trail" in opts.overlays else 0)
    g = (poses(ghost, times, trail_points=opts.trail_points if side_by_side and "trail" in
               opts.overlays else 0) if ghost is not None else None)
    label = {"mujoco": "MuJoCo", "paper": "paper model", "rolling": "rolling model"}[tr.model]
    law = tr.scenario.controller.law
    if law != "paper":  # the paper's law is the default; name any other
        label = f"{label}, law {law if len(law) < 24 else '...' + law[-21:]}"
    glabel = "" if ghost is None else {"paper": "paper model", "rolling": "rolling model",
                                       "mujoco": "MuJoCo"}[ghost.model]
    paths = [tr.position] + ([ghost.position] if ghost is not None else [])
    shown = (label, glabel) if side_by_side else (label if g is None else f"{label} (ghost: {glabel})",)
    with FrameRenderer(tr, opts, frame=paths, ghost=None if side_by_side else glabel or None,
                       labels=shown) as fr:
        for k in range(len(times)):
            if side_by_side and g is not None:
                yield np.hstack([fr.frame(p, k, label=label), fr.frame(g, k, label=glabel)])
            else:
                text = label if g is None else f"{label} (ghost: {glabel})"
                yield fr.frame(p, k, ghost=g, label=text)
