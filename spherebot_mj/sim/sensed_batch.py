"""Robots whose law reads the estimate, in the batched engine: one estimator each.

The batched engine (:mod:`spherebot_mj.sim.engine`) steps every robot of a batch with
``mujoco.batch``, which takes no Python callback. For a batch with ``[sensing] state =
"estimated"`` it runs, between steps, each robot's own copy of the single run's callback
(:func:`spherebot_mj.sim.sensed.make_callback`: the same code, hence the same arithmetic), on a
view of that robot's row of the batch's arrays. Each robot has its own
:class:`~spherebot_mj.sensing.estimator.Estimator`, noise streams, encoders and latency queue,
so robots of one batch never share state: a robot's run equals its own single run bit for bit
(tests/sim/test_sensed_batch.py).

What the single run's callback reads inside ``mj_step``, and how the engine gives it the same:

* the gyro (a velocity sensor) at the state of the coming step: before each update the engine
  computes the position and velocity stages of the updating robots (``forward(stage=VEL)``);
* the accelerometer (an acceleration sensor, computed after the callback) as the step before left
  it: the engine reads it as the last step left it, before that forward, which does not touch it;
* the sensors at the start: one ``mj_forward`` before the first step (zero control), as the
  single run does.

Python, robot by robot (about as slow as the single run's Python callback, per robot); a
compiled path may replace it, and this stays its reference.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..control import sensing
from ..errors import LawError
from ..scenario import Scenario
from . import sensed


class _Clock:
    """Physics steps completed, as :class:`~spherebot_mj.sim.callback.Clock` (set by the batch)."""

    step = 0


class _Row:
    """The MjData fields the callback reads and writes, as views of one robot's batch rows."""

    __slots__ = ("qpos", "qvel", "sensordata", "time", "ctrl")

    def __init__(self) -> None:
        self.qpos = self.qvel = self.sensordata = self.ctrl = np.empty(0)
        self.time = 0.0


class SensedBatch:
    """The estimators and callbacks of the robots of one batch (all with ``state = "estimated"``).

    Args:
      scenarios, models: the batch's robots and their compiled models (N of each).
      qpos0: (N, nq) their initial states (the estimator starts knowing them).
    """

    def __init__(self, scenarios: list[Scenario], models: list[Any], qpos0: np.ndarray):
        from ..control.state import Memory
        from .callback import checked  # the single run's check of a law's answer, as is

        self.clock = _Clock()
        self.hold = sensing.hold_steps(scenarios[0])  # the same for the batch (structure_key)
        se = [s.sensing for s in scenarios]
        dt = scenarios[0].simulation.timestep
        # with a latency, a queued command may take effect on any step; else only at updates
        self.every_step = any(int(round(x.latency / dt)) for x in se if x is not None)
        self.rows = [_Row() for _ in scenarios]
        # a law with state: each robot's own, as its single run's (control/state.py)
        self.memories = [Memory(s.law, dt=self.hold * dt) if s.law.stateful else None for s in scenarios]
        self.callbacks = [sensed.make_callback(s, checked(z or s.law, s.law.name), s.law_values, self.clock,
                                               m, q)
                          for s, m, q, z in zip(scenarios, models, qpos0, self.memories)]

    def due(self, step: int) -> bool:
        """Whether step ``step`` needs the callbacks (an update, or a command arriving)."""
        return self.every_step or step % self.hold == 0

    def updates(self, step: int) -> bool:
        """Whether the estimators update at step ``step`` (they need the gyro at its state)."""
        return step % self.hold == 0

    def control(self, step: int, ids: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, sensordata: np.ndarray,
                time: np.ndarray, ctrl: np.ndarray) -> dict[int, str]:
        """Run the callbacks of robots ``ids`` before physics step ``step``, writing ``ctrl``
        (N, nu) in place from the batch's arrays (N, ...). Returns the robots whose law failed,
        with the single run's message."""
        self.clock.step = step
        failed = {}
        for j in ids.tolist():
            row = self.rows[j]
            row.qpos, row.qvel, row.sensordata, row.ctrl = qpos[j], qvel[j], sensordata[j], ctrl[j]
            row.time = float(time[j])
            try:
                self.callbacks[j](None, row)
            except LawError as exc:
                failed[j] = str(exc)
        return failed

    def belief(self, j: int) -> list[float]:
        """Robot ``j``'s belief now, as the single run records it (:func:`sensed.belief_row`)."""
        return sensed.belief_row(self.callbacks[j].estimator)  # type: ignore[attr-defined]
