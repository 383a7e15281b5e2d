"""Videos of stored runs: frames as arrays (for notebooks), or MP4 / GIF files.

Rendering reads ``MUJOCO_GL`` (``egl`` or ``osmesa`` headless, ``glfw`` with a display)
and never sets it: in a notebook, set it before the first ``import mujoco``, e.g.
``os.environ.setdefault("MUJOCO_GL", "egl")``. A missing backend raises
``RenderError`` with the packages to install.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UsageError
from ..sim.trajectory import Trajectory
from .runs import check_trajectory, short_repr


def overlay_names(overlays: Any) -> frozenset[str]:
    """``overlays`` as names: None (all), an iterable of names, or one string of names
    separated by commas (``"axes,text"``; ``"all"``, ``"none"`` as on the command line)."""
    from ..video.render import OVERLAYS, RenderError

    if overlays is None:
        return frozenset(OVERLAYS)
    if isinstance(overlays, str):
        names = [x.strip() for x in overlays.split(",") if x.strip()]
        if names == ["all"]:
            return frozenset(OVERLAYS)
        return frozenset(x for x in names if x != "none")
    try:
        names = list(overlays)
    except TypeError:
        raise RenderError(f"overlays = {short_repr(overlays)} (--overlays): give overlay names "
                          f"({', '.join(OVERLAYS)}) as a list or one comma-separated string, "
                          "or None for all") from None
    bad = [x for x in names if not isinstance(x, str)]
    if bad:
        raise RenderError(f"overlays: {bad[0]!r} (--overlays) is not an overlay name: overlays are "
                          f"{', '.join(OVERLAYS)}")
    return frozenset(names)


def believed_ghost(tr: Trajectory) -> Trajectory:
    """``tr`` as its robot believed it (:meth:`Trajectory.believed`), or a one-line UsageError
    for a run that recorded no belief."""
    b = tr.believed()
    if b is None:
        raise UsageError(f"ghost = 'belief': this {tr.model} run of '{tr.scenario.name}' recorded no "
                         "belief (its law read the truth); the belief is recorded by MuJoCo runs "
                         "of a scenario with [sensing] state = \"estimated\"")
    return b


def _prepare(tr: Trajectory, ghost: Trajectory | str | None, side_by_side: bool,
             overlays: Iterable[str] | str | None, **kw: Any) -> tuple[Any, Trajectory | None]:
    """(VideoOptions, the ghost run): the options checked first, then the ghost given, or
    the model named (simulated), or None."""
    from ..sim.run import MODELS
    from ..video.render import VideoOptions

    check_trajectory(tr, "trajectory", samples=2)
    opts = VideoOptions(overlays=overlay_names(overlays), **kw)
    if isinstance(ghost, str) and ghost == "none":  # as --ghost none says it
        ghost = None
    if isinstance(ghost, str) and ghost == "belief":  # what the robot believed, from its own run
        ghost = believed_ghost(tr)
    if ghost is not None and not isinstance(ghost, Trajectory):
        if not isinstance(ghost, str) or ghost not in MODELS:
            raise UsageError(f"ghost = {short_repr(ghost)}: give a Trajectory, a model name "
                             f"({', '.join(MODELS)}) to simulate, \"belief\" (what the robot "
                             "believed), or None (or \"none\") for no ghost")
        from .runs import simulate

        ghost = None if ghost == tr.model else simulate(tr.scenario, ghost)
    if ghost is not None:
        check_trajectory(ghost, "ghost", samples=2)
    if side_by_side and ghost is None:
        raise UsageError("side_by_side shows the ghost's model in its own pane: give a ghost "
                         "(a Trajectory, or paper, rolling or mujoco)")
    return opts, ghost


def render_frames(
    trajectory: Trajectory, *, ghost: Trajectory | str | None = None, side_by_side: bool = False,
    width: int = 640, height: int = 480, fps: float = 30.0, speed: float = 2.0,
    camera: str = "track", start: float = 0.0, end: float | None = None,
    overlays: Iterable[str] | str | None = None,
) -> np.ndarray:
    """Every frame of the video of ``trajectory``, as one array; show it in a notebook
    with ``mediapy.show_video(frames, fps=fps)`` (where mediapy finds no ffmpeg of its own,
    neither one given to ``mediapy.set_ffmpeg`` nor one on ``PATH``, this points it at the
    one ``imageio-ffmpeg`` ships).

    Args:
      trajectory: the run to show (any model; a stored one from ``Trajectory.load``).
      ghost: a second run drawn as a translucent ball (or, ``side_by_side``, in its own
        pane); a model name (``"paper"``, ``"rolling"``, ``"mujoco"``) simulates it;
        ``"belief"``: what the robot believed (its estimate of the centre and the attitude,
        recorded by a MuJoCo run whose law reads the estimate, ``[sensing] state =
        "estimated"``); None or ``"none"`` (as ``--ghost none``): no ghost.
      side_by_side: the ghost's model in a pane of its own, right of the first.
      width: pixels per pane (even, 16 to 8192).
      height: pixels (even, 16 to 8192).
      fps: frames per second of video.
      speed: simulated seconds per video second; frames are ``speed / fps`` simulated
        seconds apart, independent of the physics timestep.
      camera: ``"track"`` (follows the ball), ``"top"`` or ``"overview"`` (both frame
        the whole stored path).
      start: the first simulated time shown, s.
      end: the last simulated time shown, s (default: the end of the run).
      overlays: any of ``axes``, ``ghost``, ``target``, ``text``, ``trail``, as a list or
        one comma-separated string (``"axes,text"``); default all.

    Returns:
      uint8 array (F, H, W, 3), or (F, H, 2 W, 3) side by side.

    Holds every frame in memory (640x480 is 0.9 MB a frame): for long videos use
    ``write_video``, which streams.
    """
    from ..video import encode

    opts, g = _prepare(trajectory, ghost, side_by_side, overlays, width=width, height=height,
                       fps=fps, speed=speed, camera=camera, start=start, end=end)
    return encode.render_frames(trajectory, opts, ghost=g, side_by_side=side_by_side)


def write_video(
    trajectory: Trajectory, path: str | Path, *, ghost: Trajectory | str | None = None,
    side_by_side: bool = False, width: int = 640, height: int = 480, fps: float = 30.0,
    speed: float = 2.0, camera: str = "track", start: float = 0.0, end: float | None = None,
    overlays: Iterable[str] | str | None = None, poster: str | Path | bool | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Render ``trajectory`` to ``path``: H.264 MP4 (yuv420p) or GIF, frames streamed to
    the encoder. Options as ``render_frames``, and:

    Args:
      path: ``.mp4`` or ``.gif`` (GIF frame delays are whole hundredths of a second).
      poster: also write a cover image, the first frame without the legend (and without
        the status text where that would cover the ball), as a PNG: ``True`` beside the
        video (its name, ``.png``), or a path ending in ``.png``.
      progress: called with (frames done, frames in all).

    Returns:
      The written path (written through a temporary file, renamed at the end).
    """
    from ..video import encode
    from .runs import writable

    out = writable(path, "path", "--out", file=True)
    if out.suffix.lower() not in (".mp4", ".gif"):
        raise UsageError(f"path = {os.fspath(path)} (--out): the video must end in .mp4 or .gif")
    picture = encode.poster_path(poster, out)
    if picture is not None:
        writable(picture, "poster", "--poster", file=True)
    opts, g = _prepare(trajectory, ghost, side_by_side, overlays, width=width, height=height,
                       fps=fps, speed=speed, camera=camera, start=start, end=end)
    return encode.write_video(trajectory, out, opts, ghost=g, side_by_side=side_by_side,
                              poster=picture, progress=progress)
