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
import math
import os
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import CallbackError, DivergenceError, SimulationError, SpherebotError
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
      ScenarioError, UsageError: the source is not a scenario or a stored run (checked
        first, with or without a display).
      ViewerError: a non-positive speed or close_after, no display (``DISPLAY`` unset),
        or the window could not open or run.
      SimulationError: a live run whose law failed (``CallbackError``: it raised, or
        returned other than three finite torques) or that diverged (``DivergenceError``).
    """
    import numbers

    for name, value, what in (("speed", speed, "> 0, simulated s per wall-clock s"),
                              ("close_after", close_after, ">= 0, s of simulated time")):
        if value is None and name == "close_after":
            continue
        if (not isinstance(value, numbers.Real) or isinstance(value, bool) or not math.isfinite(value)
                or not (value > 0 if name == "speed" else value >= 0)):
            raise ViewerError(f"{name} = {value!r} (--{name.replace('_', '-')}): must be {what}")
    if isinstance(source, (str, os.PathLike)):  # what to show, checked before the display
        path = os.fspath(source)
        if path.endswith(".npz"):
            if not os.path.exists(path):
                from ..errors import UsageError

                raise UsageError(f"stored run {path} does not exist")
            source = Trajectory.load(path)
        else:
            from ..scenario import load

            source = load(path)
    tr = source if isinstance(source, Trajectory) else None
    scenario = tr.scenario if tr is not None else source
    if not isinstance(scenario, Scenario):
        raise ViewerError(f"view takes a scenario, a stored run or a path, not {type(source).__name__}")
    if tr is not None and len(tr) < 2:
        raise ViewerError(f"the stored run has {len(tr)} sample(s): nothing to replay")
    check_display()
    import mujoco
    import mujoco.viewer

    from ..sim.model import compile_model, initial_state

    model = compile_model(scenario)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = initial_state(scenario, model)
    mujoco.mj_forward(model, data)
    say = log or (lambda line: None)
    try:
        if tr is not None:
            return _replay(mujoco, model, data, tr, speed, close_after, overlays, say)
        return _live(mujoco, model, data, scenario, speed, close_after, overlays, say)
    except SpherebotError:
        raise  # the law's failure, a divergence (SimulationError), a ViewerError: as they are
    except Exception as exc:  # noqa: BLE001 - only the window's (GLFW's) failures are left here
        msg = " ".join(str(exc).split()) or type(exc).__name__
        raise ViewerError(f"the viewer could not run: {msg}; without a window, use "
                          "spherebot-mj render SCENARIO --out a.mp4") from None


def _guarded(callback: Callable[[Any, Any], None], law: str) -> Callable[[Any, Any], None]:
    """``callback`` whose exceptions are the law's: a ``CallbackError`` naming it (the
    package's own errors, e.g. a ``LawError``, pass as they are), never the viewer's."""

    def run(m: Any, d: Any) -> None:
        try:
            callback(m, d)
        except SpherebotError:
            raise
        except Exception as exc:  # noqa: BLE001 - whatever the law raised, said as its failure
            msg = " ".join(str(exc).split())
            raise CallbackError(f"law '{law}' raised {type(exc).__name__}: {msg} at t = "
                                f"{float(d.time):.4f} s (in the viewer)") from exc

    return run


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
    from ..sim.callback import Clock, make_callback
    from ..sim.hook import control_hook
    from ..sim.patches import FloorFriction
    from .poses import Poses

    floor_friction = FloorFriction([model], [scenario])
    clock = Clock()
    law = scenario.controller.law
    callback = _guarded(make_callback(Gains.from_scenario(scenario), scenario=scenario, clock=clock),
                        law)
    duration = scenario.simulation.duration
    stop = duration if close_after is None else min(close_after, duration)
    path: list[list[float]] = [[*data.qpos[0:2], 0.01]]
    path_t = [0.0]
    frames, start = 0, time.perf_counter()
    with control_hook(callback) as messages, _window(mujoco, model, data) as handle:
        say(f"viewer: {scenario.name}, live (MuJoCo, law {law}); close the window to end")
        handle.sync()
        start = time.perf_counter()  # the window is up: real time starts now
        while handle.is_running():
            # real time (times speed), never past where the viewing stops: it ends there exactly
            goal = min((time.perf_counter() - start) * speed, stop)
            with handle.lock():
                while data.time < goal - 0.5 * model.opt.timestep:
                    try:
                        floor_friction.apply(data.qpos)  # patches: the friction under the ball
                        mujoco.mj_step(model, data)  # the law runs in here: its failures are its own
                    except SpherebotError:
                        raise
                    except Exception as exc:  # noqa: BLE001 - MuJoCo's own failure: the run's
                        raise SimulationError(f"{scenario.name}/mujoco: MuJoCo failed at t = "
                                              f"{data.time:.3f} s in the viewer: "
                                              f"{' '.join(str(exc).split())}") from exc
                    clock.step += 1
                    if data.time - path_t[-1] >= TRAIL_EVERY:
                        path.append([*data.qpos[0:2], 0.01])
                        path_t.append(data.time)
                if data.warning.number.any():
                    raise DivergenceError(
                        f"{scenario.name}/mujoco (law '{law}') diverged at t = {data.time:.3f} s in the "
                        f"viewer: {'; '.join(messages) or 'MuJoCo warning'}")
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
    from .poses import poses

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
            shown = min((time.perf_counter() - start) * speed, end)  # never past where it stops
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
