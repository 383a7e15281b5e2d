"""Encode rendered frames: H.264 MP4 (yuv420p, plays in browsers) or GIF, via mediapy.

No system ffmpeg is needed. The package's own videos are always encoded by the ffmpeg
binary that the ``imageio-ffmpeg`` wheel ships (it has libx264; mediapy's setting is
switched to it only while the encoder starts, then restored). For mediapy calls of
your own (``mediapy.show_video`` after ``render_frames``), :func:`ensure_mediapy_ffmpeg`
points mediapy at that binary only where mediapy finds no ffmpeg of its own: a path you
gave ``mediapy.set_ffmpeg``, or an ``ffmpeg`` on ``PATH``, is kept.

:func:`choose_backend` is for command lines only: it picks a working ``MUJOCO_GL`` when
none is set and there is no display (the library itself never sets it).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from queue import Queue
from typing import Any

import numpy as np

from ..sim.trajectory import Trajectory
from .render import GL_HINT, RenderError, VideoOptions, frame_times, frames

VALID_GL = ("egl", "osmesa", "glfw", "cgl", "wgl")
# The renderer (software GL on a CPU machine) and the encoder share the cores: the fastest
# x264 preset on one thread costs least (scripts/bench_render.py). Browsers play it.
X264_ARGS = ["-preset", "ultrafast", "-threads", "1"]


_FFMPEG_LOCK = threading.Lock()  # mediapy's ffmpeg setting is one global: switch it in turn


def bundled_ffmpeg() -> str:
    """The path of the ffmpeg binary that the ``imageio-ffmpeg`` wheel ships."""
    try:
        import imageio_ffmpeg

        return str(imageio_ffmpeg.get_ffmpeg_exe())
    except (ImportError, RuntimeError) as exc:
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise RenderError(f"no ffmpeg to encode videos with ({msg}): pip install imageio-ffmpeg "
                          "(it ships one), or install ffmpeg") from None


def ensure_mediapy_ffmpeg() -> None:
    """Let ``mediapy`` (``show_video``, ``write_video``) find an ffmpeg: where it finds none
    of its own (neither the one given to ``mediapy.set_ffmpeg`` nor ``ffmpeg`` on ``PATH``),
    point it at :func:`bundled_ffmpeg`. A working ffmpeg of the user's is left alone."""
    try:
        import mediapy
    except ImportError:  # mediapy is a dependency; without it there is nothing to point
        return
    with _FFMPEG_LOCK:
        if not mediapy.video_is_available():
            mediapy.set_ffmpeg(bundled_ffmpeg())


@contextlib.contextmanager
def _bundled_ffmpeg(media: Any) -> Iterator[None]:
    """Within the block, mediapy starts :func:`bundled_ffmpeg`; its setting is restored after
    (mediapy reads it when it starts the encoder process)."""
    exe = bundled_ffmpeg()
    config = getattr(media, "_config", None)
    with _FFMPEG_LOCK:
        before = getattr(config, "ffmpeg_name_or_path", None)
        media.set_ffmpeg(exe)
        try:
            yield
        finally:
            if before is not None:
                media.set_ffmpeg(before)
            if not media.video_is_available():  # the user's is gone: leave one that works
                media.set_ffmpeg(exe)


def _mediapy() -> Any:
    import mediapy

    return mediapy


def poster_path(poster: Any, video: str | Path) -> Path | None:
    """Where ``write_video``'s ``poster`` goes: None or False, nowhere; True, beside the
    video with its name and ``.png``; a path (``.png``), there. Anything else: one line."""
    if poster is None or poster is False:
        return None
    if poster is True:
        return Path(video).with_suffix(".png")
    if isinstance(poster, (str, os.PathLike)) and not isinstance(poster, bytes):
        path = Path(poster)
        if path.suffix.lower() != ".png":
            raise RenderError(f"poster = {os.fspath(poster)!r}: the poster is a PNG; give a path "
                              "ending in .png, or True for one beside the video")
        return path
    raise RenderError(f"poster = {poster!r}: give True (a PNG beside the video), a path ending "
                      f"in .png, or None, not a {type(poster).__name__}")


def write_video(
    tr: Trajectory,
    path: str | Path,
    opts: VideoOptions | None = None,
    *,
    ghost: Trajectory | None = None,
    side_by_side: bool = False,
    poster: str | Path | bool | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Render ``tr`` (with an optional ghost) to ``path`` (.mp4 or .gif), frames streamed.

    Args:
      poster: also write the cover image (the first frame without the legend, and without
        the status text where it would cover the ball) as a PNG: True beside the
        video (its name, ``.png``), or a path ending in ``.png``.
      progress: called with (frames done, total frames).
    Returns the written path. Writes through a temporary file renamed at the end.
    """
    opts = opts or VideoOptions()
    media = _mediapy()
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise RenderError(f"{path}: the video must end in .mp4 or .gif")
    poster_file = poster_path(poster, path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif" and abs(100.0 / opts.fps - round(100.0 / opts.fps)) > 1e-9:
        import warnings

        from ..errors import SpherebotWarning

        shown = 100.0 / max(1, round(100.0 / opts.fps))
        warnings.warn(f"{path.name}: GIF stores frame delays in hundredths of a second, so {opts.fps:g} "
                      f"frames/s plays at {shown:.3g}; choose a rate that divides 100 (10, 20, 25, 50) "
                      "for true timing, or write an .mp4", SpherebotWarning, stacklevel=2)
    total = len(frame_times(tr, opts))
    width = opts.width * (2 if side_by_side and ghost is not None else 1)
    tmp = path.with_name(f".{path.stem}.partial{suffix}")
    codec = "gif" if suffix == ".gif" else "h264"

    def write_poster(img: np.ndarray) -> None:
        assert poster_file is not None
        poster_file.parent.mkdir(parents=True, exist_ok=True)
        media.write_image(poster_file, img)

    try:
        with contextlib.ExitStack() as stack:
            with _bundled_ffmpeg(media):  # mediapy starts its ffmpeg on entering the writer
                writer = stack.enter_context(media.VideoWriter(
                    tmp, shape=(opts.height, width), fps=opts.fps, codec=codec,
                    encoded_format="yuv420p" if codec == "h264" else None,
                    ffmpeg_args=X264_ARGS if codec == "h264" else []))
            _tune_encoder(writer)
            # A frame is far larger than a pipe's buffer: hand frames to ffmpeg from a thread,
            # so that rendering the next frame overlaps encoding this one.
            queue: Queue = Queue(maxsize=4)
            failure: list[BaseException] = []

            def feed() -> None:
                while (item := queue.get()) is not None:
                    if not failure:
                        try:
                            writer.add_image(item)
                        except BaseException as exc:  # noqa: BLE001 - re-raised below
                            failure.append(exc)

            feeder = threading.Thread(target=feed, daemon=True)
            feeder.start()
            try:
                for k, img in enumerate(frames(tr, opts, ghost=ghost, side_by_side=side_by_side,
                                               poster=None if poster_file is None else write_poster)):
                    if failure:
                        break
                    queue.put(img)
                    if progress is not None:
                        progress(k + 1, total)
            finally:
                queue.put(None)
                feeder.join()
            if failure:
                raise failure[0]
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _tune_encoder(writer: object) -> None:
    """Let the encoder run on the cycles the renderer leaves idle (software GL keeps about
    1.5 of 2 cores busy here): at equal priority it slows rendering more than it costs.
    And widen its input pipe to a whole frame (Linux), so that a frame is one write, not
    fifteen 64 KiB handovers between the processes."""
    proc = getattr(writer, "_popen", None)  # mediapy's ffmpeg process, if it is exposed
    if proc is None:
        return
    try:
        os.setpriority(os.PRIO_PROCESS, proc.pid, 19)
    except (OSError, AttributeError):
        pass  # not permitted here: encode at normal priority
    try:
        import fcntl

        fcntl.fcntl(proc.stdin.fileno(), fcntl.F_SETPIPE_SZ, 1 << 20)
    except (ImportError, OSError, AttributeError, ValueError):
        pass  # not Linux, or above /proc/sys/fs/pipe-max-size: the default pipe


def render_frames(tr: Trajectory, opts: VideoOptions, **kw) -> np.ndarray:  # type: ignore[no-untyped-def]
    """All frames as one array (F, H, W, 3), for tests and notebooks (where mediapy is
    then pointed at an ffmpeg if it has none: :func:`ensure_mediapy_ffmpeg`)."""
    ensure_mediapy_ffmpeg()
    return np.stack(list(frames(tr, opts, **kw)))


def _probe(backend: str) -> str | None:
    """None if ``backend`` makes a GL context in a fresh process, else the reason."""
    code = ("import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco/>'); "
            "r = mujoco.Renderer(m, 16, 16); r.render(); r.close()")
    env = dict(os.environ, MUJOCO_GL=backend)
    if backend == "osmesa":
        env.setdefault("PYOPENGL_PLATFORM", "osmesa")
    try:
        res = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                             timeout=60)
    except subprocess.TimeoutExpired:
        return "timed out"
    if res.returncode == 0:
        return None
    lines = [x for x in res.stderr.strip().splitlines() if x.strip()]
    return lines[-1][:160] if lines else f"exit status {res.returncode}"


def check_gl_env() -> None:
    """Raise RenderError if MUJOCO_GL holds a value MuJoCo rejects at import."""
    value = os.environ.get("MUJOCO_GL", "").strip().lower()
    if value and value not in VALID_GL and value != "disable":
        raise RenderError(f"MUJOCO_GL={value} is not a MuJoCo rendering backend: use egl or osmesa "
                          "(headless) or glfw, or unset it")


def choose_backend(log: Callable[[str], None]) -> str:
    """For command lines: keep MUJOCO_GL if set, else pick egl or osmesa when headless.

    Must run before mujoco is imported. Says what it chose; raises RenderError with
    what was tried when nothing works.
    """
    check_gl_env()
    current = os.environ.get("MUJOCO_GL", "").strip().lower()
    if current:
        return current
    if os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or sys.platform == "darwin":
        return "glfw"
    tried = []
    for backend in ("egl", "osmesa"):
        reason = _probe(backend)
        if reason is None:
            os.environ["MUJOCO_GL"] = backend
            if backend == "osmesa":
                os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")
            log(f"MUJOCO_GL is unset and there is no display: rendering with MUJOCO_GL={backend}")
            return backend
        tried.append(f"{backend}: {reason}")
    raise RenderError("no OpenGL backend works here (tried " + "; ".join(tried) + f"): {GL_HINT}")


REPORT_VIDEO = VideoOptions(width=480, height=360, fps=20.0, speed=4.0)


def report_videos(
    out: Path, names: list[str], opts: VideoOptions = REPORT_VIDEO, *,
    log: Callable[[str], None] = print, jobs: int = 1,
) -> list[Path]:
    """Render ``out/videos/<scenario>.mp4`` (+ poster PNG) from the stored MuJoCo runs of a
    validate folder, with the paper model as the ghost (for a law that reads the estimate, the
    robot's belief: :meth:`~spherebot_mj.sim.trajectory.Trajectory.believed`). Never simulates.
    ``jobs`` videos are
    rendered at once, each in a process of its own (each renders and encodes on one core)."""
    todo = [n for n in names if (out / "runs" / n / "main" / "mujoco.npz").exists()]
    written = []
    if jobs <= 1 or len(todo) <= 1:
        for n in todo:
            written.append(_report_video(out, n, opts))
            log(f"        {n}: video {written[-1].relative_to(out)}")
        return written
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(max_workers=min(jobs, len(todo)),
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        for n, path in zip(todo, pool.map(_report_video, [out] * len(todo), todo, [opts] * len(todo))):
            log(f"        {n}: video {path.relative_to(out)}")
            written.append(path)
    return written


def _report_video(out: Path, n: str, opts: VideoOptions) -> Path:
    run = out / "runs" / n / "main"
    tr = Trajectory.load(run / "mujoco.npz")
    ghost = tr.believed()  # a robot that reads its estimate: where it believed it was
    if ghost is None and (run / "paper.npz").exists():
        ghost = Trajectory.load(run / "paper.npz")
    path = out / "videos" / f"{n}.mp4"
    write_video(tr, path, opts, ghost=ghost, poster=True)
    return path
