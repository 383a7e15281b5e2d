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
the first seconds, a legend: in the bottom corner away from the ball, only where it fits
(within 30 % of the height, below the text) and covers no ball; not at all in frames as
small as 160 x 120. Sizes run from 16 to :data:`MAX_SIZE` pixels a side. The ``top`` and
``overview`` cameras frame the whole stored path (:mod:`.framing`); ``track`` follows the ball.

The OpenGL backend comes from ``MUJOCO_GL``, which this module reads and never sets.
"""

from __future__ import annotations

import math
import numbers
import os
import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SpherebotError
from ..sim.trajectory import Trajectory
from .framing import frame_cameras, project
from .overlay import fit_legend, status_layout, status_lines
from .palette import LEGEND_SECONDS, legend
from .poses import Poses, overlay_text, poses
from .scene_overlays import SceneOverlays

OVERLAYS = ("axes", "ghost", "target", "text", "trail")
CAMERAS = ("track", "top", "overview")
MAX_SIZE = 8192  # px, per side of a pane: within H.264's largest level (8192 x 4320) and the
# offscreen framebuffer GL contexts make (llvmpipe: up to 16384; the scene asks 1920 x 1080
# and FrameRenderer raises it to the video's size)
GL_HINT = ("set MUJOCO_GL=egl (Debian packages libegl1 and libgl1-mesa-dri) or MUJOCO_GL=osmesa "
           "(Debian package libosmesa6)")


class RenderError(SpherebotError):
    """No OpenGL context, or bad rendering options."""


def _is_number(v: Any) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_))


@dataclass(frozen=True)
class VideoOptions:
    """What to render. Sizes in pixels; ``speed`` is simulated seconds per video second.

    A bad option raises ``RenderError`` naming the parameter as the API spells it, then
    the command line's flag: ``width = 161 (--width): ...``.
    """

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
            whole = isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))
            if not whole or int(v) < 16 or int(v) % 2:
                raise RenderError(f"{name} = {v!r} (--{name}): must be an even number of pixels "
                                  f"from 16 to {MAX_SIZE} (H.264)")
            if int(v) > MAX_SIZE:
                raise RenderError(f"{name} = {v} (--{name}): above {MAX_SIZE} px, the largest frame "
                                  f"rendered (H.264's largest level, and what offscreen GL buffers "
                                  f"hold): choose at most {MAX_SIZE}")
            object.__setattr__(self, name, int(v))
        for name, what in (("fps", "frames per second of video"),
                           ("speed", "simulated seconds per video second")):
            v = getattr(self, name)
            if not _is_number(v) or not math.isfinite(v) or not v > 0:
                raise RenderError(f"{name} = {v!r} (--{name}): must be > 0 and finite ({what})")
            object.__setattr__(self, name, float(v))
        for name in ("start", "end"):
            v = getattr(self, name)
            if v is None and name == "end":
                continue
            if not _is_number(v) or not math.isfinite(v):
                raise RenderError(f"{name} = {v!r} (--{name}): must be a finite time, s")
            object.__setattr__(self, name, float(v))
        if not isinstance(self.camera, str) or self.camera not in CAMERAS:
            raise RenderError(f"camera = {self.camera!r} (--camera): cameras are {', '.join(CAMERAS)}")
        bad = sorted(str(x) for x in set(self.overlays) - set(OVERLAYS))
        if bad:
            raise RenderError(f"overlays: unknown overlay {bad[0]!r} (--overlays): overlays are "
                              f"{', '.join(OVERLAYS)}")


def frame_times(tr: Trajectory, opts: VideoOptions) -> np.ndarray:
    """Simulated time (s) of each video frame: start, start + speed / fps, ... <= end."""
    end = tr.t[-1] if opts.end is None else min(opts.end, tr.t[-1])
    if not tr.t[0] <= opts.start < end:
        raise RenderError(
            f"time span {opts.start:g} .. {end:g} s is empty or outside the run (0 .. {tr.t[-1]:g} s): "
            "choose start and end (--start, --end) within it"
        )
    n = int(np.floor((end - opts.start) * opts.fps / opts.speed + 1e-9)) + 1
    return opts.start + np.arange(n) * opts.speed / opts.fps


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
        self._legend = legend(ghost=ghost, overlays=opts.overlays, ground=tr.scenario.ground)
        self._legend_frames = int(round(LEGEND_SECONDS * opts.fps))
        self._legend_patches: dict[str, np.ndarray | None] = {}  # per label (its font); None: no fit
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

    def frame(self, p: Poses, k: int, *, ghost: Poses | None = None, label: str = "",
              poster: bool = False) -> np.ndarray:
        """The image (height, width, 3) uint8 of frame ``k``. ``poster``: the video's cover
        image: no legend, and no status text where it would cover a ball (small frames
        followed by the ``track`` camera, e.g. 160 x 120)."""
        mj, d, ov, r = self._mj, self.data, self.opts.overlays, self.radius
        d.qpos[0:3], d.qpos[3:7] = p.position[k], p.quat[k]
        mj.mj_kinematics(self.model, d)
        mj.mj_comPos(self.model, d)  # the tracking camera follows the subtree centre of mass
        mj.mj_camlight(self.model, d)
        self.renderer.update_scene(d, camera=self.opts.camera, scene_option=self.option)
        SceneOverlays(self.renderer.scene, radius=r, px=self._px).draw(p, k, ghost=ghost, overlays=ov)
        img = self.renderer.render()
        top = 0
        balls = [p.position[k]] + ([ghost.position[k]] if ghost is not None and "ghost" in ov else [])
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
            if not (poster and _covers(self.ball_boxes(balls), 0, 0, w, h)):
                img[:h, :w] = patch[:h, :w]
                top = h
        if not poster and k < self._legend_frames and self._legend:  # with or without the text
            self._draw_legend(img, label, balls, top=top)
        return img

    def legend_patch(self, label: str = "") -> np.ndarray | None:
        """The legend as drawn in a pane labelled ``label``, or None where it does not fit
        (:func:`~.overlay.fit_legend`: within 30 % of the height and the width; at 160 x 120
        it does not)."""
        if label not in self._legend_patches:
            W, H = self.opts.width, self.opts.height
            self._legend_patches[label] = fit_legend(status_layout(W, H, label)[0], self._legend, W, H)
        return self._legend_patches[label]

    def ball_boxes(self, centres: list[np.ndarray]) -> list[tuple[float, float, float, float]]:
        """(left, top, right, bottom) px of each ball (centre, the ball's radius) in the current
        image, a pixel of margin around it; balls behind the camera are left out."""
        W, H, r = self.opts.width, self.opts.height, self.radius
        cam = self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_CAMERA, self.opts.camera)
        axes = self.data.cam_xmat[cam].reshape(3, 3)[:, :2].T  # the image's right and up, world
        boxes = []
        for c in centres:
            pts = np.vstack([c, c + r * axes[0], c - r * axes[0], c + r * axes[1], c - r * axes[1]])
            px = project(self.model, self.data, self.opts.camera, pts, width=W, height=H)
            if np.all(np.isfinite(px)):
                (u0, v0), (u1, v1) = px.min(axis=0), px.max(axis=0)
                boxes.append((u0 - 2.0, v0 - 2.0, u1 + 2.0, v1 + 2.0))
        return boxes

    def _draw_legend(self, img: np.ndarray, label: str, balls: list[np.ndarray], *, top: int) -> None:
        """The legend in a bottom corner of ``img`` below ``top`` px, the one away from the
        ball, where it covers no ball (else none in this frame)."""
        H, W = img.shape[:2]
        patch = self.legend_patch(label)
        if patch is None or patch.shape[0] > H - top:
            return
        h, w = patch.shape[:2]
        boxes = self.ball_boxes(balls)
        u = 0.5 * (boxes[0][0] + boxes[0][2]) if boxes else W / 2
        for x in ((W - w, 0) if u < W / 2 else (0, W - w)):  # the ball on the left: legend right
            if not _covers(boxes, x, H - h, x + w, H):
                img[H - h:, x:x + w] = patch
                return


def _covers(boxes: list[tuple[float, float, float, float]], x0: float, y0: float, x1: float,
            y1: float) -> bool:
    """Whether the rectangle [x0, x1) x [y0, y1) px overlaps any of ``boxes`` (l, t, r, b)."""
    return any(b[0] < x1 and b[2] > x0 and b[1] < y1 and b[3] > y0 for b in boxes)


# how a video names the run it shows, and its ghost
LABELS = {"mujoco": "MuJoCo", "paper": "paper model", "rolling": "rolling model",
          "belief": "robot's belief"}


def frames(
    tr: Trajectory, opts: VideoOptions, *, ghost: Trajectory | None = None,
    side_by_side: bool = False, poster: Callable[[np.ndarray], None] | None = None,
) -> Iterator[np.ndarray]:
    """Yield every frame (height, width or 2 width, 3) uint8 of the video of ``tr``;
    ``poster`` is called first with the cover image: the first frame drawn as
    ``FrameRenderer.frame(..., poster=True)`` draws it (no legend)."""
    times = frame_times(tr, opts)
    p = poses(tr, times, trail_points=opts.trail_points if "trail" in opts.overlays else 0)
    g = (poses(ghost, times, trail_points=opts.trail_points if side_by_side and "trail" in
               opts.overlays else 0) if ghost is not None else None)
    label = LABELS[tr.model]
    law = tr.scenario.controller.law
    if law != "paper":  # the paper's law is the default; name any other
        label = f"{label}, law {law if len(law) < 24 else '...' + law[-21:]}"
    glabel = "" if ghost is None else LABELS[ghost.model]
    paths = [tr.position] + ([ghost.position] if ghost is not None else [])
    shown = (label, glabel) if side_by_side else (label if g is None else f"{label} (ghost: {glabel})",)
    with FrameRenderer(tr, opts, frame=paths, ghost=None if side_by_side else glabel or None,
                       labels=shown) as fr:

        def draw(k: int, cover: bool = False) -> np.ndarray:
            if side_by_side and g is not None:
                return np.hstack([fr.frame(p, k, label=label, poster=cover),
                                  fr.frame(g, k, label=glabel, poster=cover)])
            return fr.frame(p, k, ghost=g, label=shown[0], poster=cover)

        if poster is not None:
            poster(draw(0, cover=True))
        for k in range(len(times)):
            yield draw(k)
