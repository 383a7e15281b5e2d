"""MuJoCo's own interactive viewer (``mujoco.viewer``), live or replaying a stored run.

* **Live** (a scenario): the physics steps in real time (times ``speed``) with the
  scenario's law in ``mjcb_control``, the Python callback (rate and noise included), and
  stops stepping at ``simulation.duration``.
* **Replay** (a ``Trajectory``): the stored states are shown at their own times
  (times ``speed``); nothing is simulated. MuJoCo runs show their ``qpos``, the idealized
  models their position and R.

Both draw the video's overlays where the viewer allows (``scene_overlays``: line of
sight, vertical, trail; the target disc), from the ``track`` camera (the viewer's mouse
still moves it). The window needs a display (``DISPLAY``; ``xvfb-run`` gives one
headless) and GLFW, which MuJoCo's wheel brings.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import SpherebotError
from ..scenario import Scenario
from ..sim.trajectory import Trajectory

VIEW_OVERLAYS = frozenset({"axes", "trail"})
TRAIL_EVERY = 0.1  # s of simulated time between the live trail's points


class ViewerError(SpherebotError):
    """No display to open a window on, or the viewer could not start."""


@dataclass(frozen=True)
class ViewSummary:
    """What a viewing showed: frames drawn, the simulated time reached (s), wall time (s)."""

    frames: int
    sim_time: float
    wall_time: float


HINT = "run it under xvfb-run, or write a video instead: spherebot-mj render SCENARIO --out a.mp4"


def check_display() -> None:
    """Raise ``ViewerError`` in one line where no window can open: no ``DISPLAY``, or
    one GLFW cannot reach (MuJoCo's viewer would otherwise end the process itself)."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY")
                                                 or os.environ.get("WAYLAND_DISPLAY")):
        raise ViewerError(f"no display to open the viewer on (DISPLAY is unset): {HINT}")
    try:
        import glfw
    except ImportError as exc:  # the glfw package comes with mujoco
        raise ViewerError(f"the viewer needs GLFW ({exc}): pip install glfw, or {HINT}") from None
    errors: list[str] = []
    previous = glfw.set_error_callback(lambda code, text: errors.append(
        text.decode() if isinstance(text, bytes) else str(text)))
    try:
        ok = glfw.init()
    except Exception as exc:  # noqa: BLE001 - pyglfw raises on some platforms instead
        ok, errors = False, [*errors, str(exc)]
    finally:
        glfw.set_error_callback(previous)  # type: ignore[arg-type]
    if not ok:
        display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
        why = " ".join(" ".join(errors).split()) or "glfw.init() failed"
        raise ViewerError(f"cannot open a window on display {display!r} ({why}): {HINT}")


def view(source: str | os.PathLike[str] | Scenario | Trajectory, *, speed: float = 1.0,
         close_after: float | None = None,
         overlays: frozenset[str] = VIEW_OVERLAYS,
         log: Callable[[str], None] | None = None) -> ViewSummary:
    """Open MuJoCo's viewer on ``source`` until its window is closed.

    Args:
      source: a ``Scenario``, a built-in name or a TOML path (live: the physics steps in
        real time with the law in ``mjcb_control``), or a stored ``Trajectory`` or the path
        of its ``.npz`` (replayed, nothing simulated).
      speed: simulated seconds per wall-clock second.
      close_after: close by itself once this much simulated time (s) has been shown.
      overlays: of ``axes`` (line of sight and vertical) and ``trail``.
      log: called with one line when the window opens.

    Returns:
      How many frames were drawn, the simulated time reached (s) and the wall time (s).

    Raises:
      ViewerError: no display (``DISPLAY`` unset), a non-positive speed, or the window
        could not open; a live run that diverges.
    """
    check_display()
    if not speed > 0:
        raise ViewerError(f"speed = {speed}: must be > 0")
    import mujoco
    import mujoco.viewer

    from ..sim.model import compile_model, initial_state

    if isinstance(source, (str, os.PathLike)):
        path = os.fspath(source)
        if path.endswith(".npz"):
            source = Trajectory.load(path)
        else:
            from ..scenario import load

            source = load(path)
    tr = source if isinstance(source, Trajectory) else None
    scenario = tr.scenario if tr is not None else source
    if not isinstance(scenario, Scenario):
        raise ViewerError(f"view takes a scenario, a stored run or a path, not {type(source).__name__}")
    model = compile_model(scenario)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = initial_state(scenario, model)
    mujoco.mj_forward(model, data)
    say = log or (lambda line: None)
    try:
        if tr is not None:
            return _replay(mujoco, model, data, tr, speed, close_after, overlays, say)
        return _live(mujoco, model, data, scenario, speed, close_after, overlays, say)
    except ViewerError:
        raise
    except Exception as exc:  # noqa: BLE001 - GLFW failures become one line
        if isinstance(exc, SpherebotError):
            raise
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise ViewerError(f"the viewer could not run: {msg}; without a window, use "
                          "spherebot-mj render SCENARIO --out a.mp4") from None


@contextlib.contextmanager
def _window(mujoco: Any, model: Any, data: Any) -> Iterator[Any]:
    """The viewer's handle; on leaving, the window is closed and its thread has ended
    (MuJoCo's viewer thread is a daemon: left running, it crashes in GLFW's exit handler)."""
    before = set(threading.enumerate())
    handle = mujoco.viewer.launch_passive(model, data, show_left_ui=False, show_right_ui=False)
    ui = [t for t in threading.enumerate() if t not in before]
    try:
        with handle.lock():
            handle.opt.sitegroup[3] = 1  # the target disc
            handle.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            handle.cam.fixedcamid = model.camera("track").id
        yield handle
    finally:
        handle.close()
        for t in ui:
            t.join(timeout=10.0)


def _draw(handle: Any, p: Any, k: int, radius: float, overlays: frozenset[str]) -> None:
    from .scene_overlays import SceneOverlays

    with handle.lock():
        handle.user_scn.ngeom = 0
        SceneOverlays(handle.user_scn, radius=radius, px=2.0).draw(p, k, ghost=None, overlays=overlays)


def _live(mujoco: Any, model: Any, data: Any, scenario: Scenario, speed: float,
          close_after: float | None, overlays: frozenset[str], say: Callable[[str], None]) -> ViewSummary:
    from ..control.gains import Gains
    from ..sim.closed_loop import Clock, make_callback
    from ..sim.hook import control_hook
    from .render import Poses

    clock = Clock()
    callback = make_callback(Gains.from_scenario(scenario), scenario=scenario, clock=clock)
    duration = scenario.simulation.duration
    stop = duration if close_after is None else min(close_after, duration)
    path: list[list[float]] = [[*data.qpos[0:2], 0.01]]
    path_t = [0.0]
    frames, start = 0, time.perf_counter()
    with control_hook(callback) as messages, _window(mujoco, model, data) as handle:
        say(f"viewer: {scenario.name}, live (MuJoCo, law {scenario.controller.law}); close the window to end")
        handle.sync()
        start = time.perf_counter()  # the window is up: real time starts now
        while handle.is_running():
            goal = min((time.perf_counter() - start) * speed, duration)
            with handle.lock():
                while data.time < goal - 0.5 * model.opt.timestep:
                    mujoco.mj_step(model, data)
                    clock.step += 1
                    if data.time - path_t[-1] >= TRAIL_EVERY:
                        path.append([*data.qpos[0:2], 0.01])
                        path_t.append(data.time)
                if data.warning.number.any():
                    raise ViewerError(f"the simulation diverged at t = {data.time:.3f} s: "
                                      f"{'; '.join(messages) or 'MuJoCo warning'}")
            q = data.qpos[3:7] / np.linalg.norm(data.qpos[3:7])
            p = Poses(np.array([0.0, data.time]), np.array([data.qpos[0:3]] * 2),
                      np.array([q, q]), np.array([data.qvel[3:6]] * 2),
                      np.array(path_t), np.array(path))
            _draw(handle, p, 1, scenario.robot.radius, overlays)
            handle.sync()
            frames += 1
            if close_after is not None and data.time >= stop - 0.5 * model.opt.timestep:
                break
            time.sleep(1 / 120)
    return ViewSummary(frames, float(data.time), time.perf_counter() - start)


def _replay(mujoco: Any, model: Any, data: Any, tr: Trajectory, speed: float,
            close_after: float | None, overlays: frozenset[str], say: Callable[[str], None]) -> ViewSummary:
    from .render import poses

    end = float(tr.t[-1]) if close_after is None else min(close_after, float(tr.t[-1]))
    times = np.arange(float(tr.t[0]), float(tr.t[-1]) + 1e-9, 1 / 60)  # 60 Hz of simulated time
    P = poses(tr, times, trail_points=64)
    frames, start = 0, time.perf_counter()
    with _window(mujoco, model, data) as handle:
        say(f"viewer: replaying the stored {tr.model} run of {tr.scenario.name}; close the window to end")
        handle.sync()
        start = time.perf_counter()
        shown = 0.0
        while handle.is_running():
            shown = min((time.perf_counter() - start) * speed, float(tr.t[-1]))
            k = min(int(np.searchsorted(times, shown, side="right")) - 1, len(times) - 1)
            with handle.lock():
                data.qpos[0:3], data.qpos[3:7] = P.position[k], P.quat[k]
                mujoco.mj_kinematics(model, data)
                mujoco.mj_comPos(model, data)
                mujoco.mj_camlight(model, data)
            _draw(handle, P, k, tr.scenario.robot.radius, overlays)
            handle.sync()
            frames += 1
            if close_after is not None and shown >= end:
                break
            time.sleep(1 / 120)
    return ViewSummary(frames, shown, time.perf_counter() - start)
