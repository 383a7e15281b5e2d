"""The MuJoCo callback of a law that reads the estimate, not the truth (``[sensing] state =
"estimated"``).

At every update (``sensing.rate``; the first call of each ``hold``-th physics step) it reads
MuJoCo's gyro and accelerometer at the IMU's site, lets the run's
:class:`~spherebot_mj.sensing.estimator.Estimator` update its belief (the sensors' errors and
the fixes from outside are the estimator's), calls the law on that belief, and queues the
motors' commands to take effect ``sensing.latency`` later (zero torque until the first
arrives). The accelerometer reads the acceleration of the physics step before (MuJoCo
computes acceleration sensors after the control callback): a delay of one step, as a real
IMU's sample is older than the command it serves. The compiled callback
(:mod:`spherebot_mj.control.compiled_sensed`) does the same with the same sensing buffer and
estimator, bit for bit; this one runs where that does not (a wheeled robot, a law with state, a
law numba cannot compile, ``use_compiled=False``), and the batched C engine runs it for each of
its robots there (:mod:`spherebot_mj.sim.sensed_batch`). MJX refuses it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from .. import actuation, so3
from ..control import compiled_sensed, sensing
from ..errors import LawError
from ..scenario import Scenario
from ..sensing import plugin
from ..sensing.estimator import Estimator
from .model import ACCELEROMETER, GYRO


def make_callback(scenario: Scenario, law: Callable[..., Any], values: tuple[float, ...], clock: Any,
                  model: mujoco.MjModel, qpos0: np.ndarray) -> Callable[..., None]:
    """The held callback of a law on the estimate; ``law(t, x, y, R, w, values, h)`` checks its
    answer. The callback's ``estimator`` attribute is the run's estimator (for recording)."""
    se = scenario.sensing
    assert se is not None
    act = actuation.of(scenario)
    drive, momentum = act.drive(scenario), act.momentum(scenario)
    hold = sensing.hold_steps(scenario)
    lag = int(round(se.latency / scenario.simulation.timestep))
    gyro = model.sensor_adr[model.sensor(GYRO).id]
    acc = model.sensor_adr[model.sensor(ACCELEROMETER).id]
    estimator = estimator_of(scenario, qpos0)
    encoders = Encoders(se.encoder_cpr, model.nq - 7, hold * scenario.simulation.timestep)
    queue: deque[tuple[int, np.ndarray]] = deque()
    last: dict[str, Any] = {"step": -1, "ctrl": np.zeros(model.nu)}

    def callback(_m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if last["step"] != clock.step:
            last["step"] = clock.step
            if clock.step % hold == 0:
                data = d.sensordata
                try:
                    estimator.update(float(d.time), data[gyro:gyro + 3].tolist(), data[acc:acc + 3].tolist(),
                                     (float(d.qpos[0]), float(d.qpos[1])))
                    x, y, R, w = estimator.belief()
                    ok = all(math.isfinite(v) for v in (x, y, *R, *w))
                except Exception:  # noqa: BLE001 - a user's estimator: it stops the run as a law would
                    ok = False
                if not ok:
                    raise LawError(plugin.failure_message(estimator.code.name, float(d.time)))
                # the shell's rate as estimated; the wheels' speeds as their encoders read them
                measured = [0.0, 0.0, 0.0, *w, *encoders.speeds(d)]
                t1, t2, t3 = law(d.time, x, y, R, w, values, momentum(measured))
                c = np.empty(model.nu)
                drive(t1, t2, t3, measured, c)
                queue.append((clock.step + lag, c))
            while queue and queue[0][0] <= clock.step:
                last["ctrl"] = queue.popleft()[1]
        d.ctrl[:] = last["ctrl"]

    callback.estimator = estimator  # type: ignore[attr-defined]
    return callback


def attach(estimator: Estimator, model: mujoco.MjModel, userdata: np.ndarray) -> None:
    """The compiled callback's way to the run's sensing: ``userdata`` (the model's) points at
    the estimator's buffer (see :func:`spherebot_mj.control.compiled_sensed.attach`)."""
    compiled_sensed.attach(estimator.buf, userdata, int(model.sensor_adr[model.sensor(GYRO).id]),
                           int(model.sensor_adr[model.sensor(ACCELEROMETER).id]))


def estimator_of(scenario: Scenario, qpos0: np.ndarray) -> Estimator:
    """The estimator of a run starting at ``qpos0`` (7+,): knowing its attitude and position."""
    qw, qx, qy, qz = (float(v) for v in qpos0[3:7])
    return Estimator(scenario, (qw, qx, qy, qz), float(qpos0[0]), float(qpos0[1]))


class Encoders:
    """The wheels' speeds as their encoders give them: with ``cpr`` counts a revolution, the
    counts gained since the last update over its interval ``dt`` (s), 2 pi dN / (cpr dt); with
    ``cpr`` 0, the speeds themselves. The first update has no interval yet: it reads 0."""

    def __init__(self, cpr: int, k: int, dt: float):
        self._cpr, self._k, self._dt = cpr, k, dt
        self._last: list[float] | None = None

    def speeds(self, d: mujoco.MjData) -> list[float]:
        if not self._cpr:
            return d.qvel.tolist()[6:6 + self._k]
        counts = [math.floor(a * self._cpr / (2.0 * math.pi)) for a in d.qpos.tolist()[7:7 + self._k]]
        last, self._last = self._last, counts
        if last is None:
            return [0.0] * self._k
        return [2.0 * math.pi * (n - m) / (self._cpr * self._dt) for n, m in zip(counts, last)]


BELIEF = 13  # recorded per sample: x, y (m), quaternion (w, x, y, z), gyro bias and body rate
# (rad/s, body), the fixes fused so far; as of the estimator's last update


def belief_row(estimator: Estimator) -> list[float]:
    """What the estimator believes now, as recorded: (x, y, qw, qx, qy, qz, b1, b2, b3, w1, w2,
    w3, fixes)."""
    return estimator.row()


def extras(rows: np.ndarray) -> dict[str, np.ndarray]:
    """The trajectory's belief arrays from the recorded rows (N, :data:`BELIEF`)."""
    q = rows[:, 2:6]
    return {"belief_position": rows[:, 0:2].copy(), "belief_quaternion": q.copy(),
            "belief_rotation": so3.quat_to_matrix(q) if len(q) else np.empty((0, 3, 3)),
            "belief_gyro_bias": rows[:, 6:9].copy(), "belief_angular_velocity": rows[:, 9:12].copy(),
            "belief_fixes": rows[:, 12].copy()}
