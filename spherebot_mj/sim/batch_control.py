"""The batched engine's controllers in Python, between ``mujoco.batch``'s steps.

``mujoco.batch`` refuses Python callbacks, so where the compiled callback does not run
(a controller rate or noise, a law numba cannot compile, ``use_compiled=False``) the engine
calls one of these before each physics step, with the step's index:

* :class:`NumpyControl`: the scenario's law on arrays (N,) over the robots, with the same
  arithmetic as the single run's callback, writing the batch's ctrl; noise, the
  zero-order hold of a controller rate, a law with state and the wheels' drive as the
  single run has them;
* :class:`EstimatedControl`: each robot's own estimator and law (:mod:`.sensed_batch`).

Both stop a robot whose law fails through :class:`~.batch_health.BatchHealth`.
"""

from __future__ import annotations

from typing import Any, Protocol

import mujoco
import numpy as np

from .. import so3
from ..actuation import wheels_math
from ..control import sensing
from ..control.answer import failure_message, three_torques
from ..control.gains import Gains, saturate
from ..control.state import BatchMemory
from ..scenario import Scenario
from .batch_health import BatchHealth
from .patches import FloorFriction
from .sensed_batch import SensedBatch


class BatchControl(Protocol):
    """Writes the batch's ctrl before physics step ``step`` (0, 1, ...)."""

    def __call__(self, step: int) -> None: ...


class NumpyControl:
    """The law of ``scenarios`` on arrays, for ``batch``'s robots (see the module's docstring).

    Args:
      qpos, qvel, ctrl: the batch's bound arrays (N, nq), (N, nv), (N, nu).
      gains: the robots' law and values (:meth:`Gains.stack`).
      memory: a law with state's, one state per robot (None: a law without).
      wheel_data: the drive's data per robot, rows (N,) (wheeled robots; None: body torques).
    """

    def __init__(self, scenarios: list[Scenario], health: BatchHealth, *, qpos: np.ndarray, qvel: np.ndarray,
                 ctrl: np.ndarray, gains: Gains, memory: BatchMemory | None,
                 wheel_data: list[np.ndarray] | None) -> None:
        s0 = scenarios[0]
        self.health, self.qpos, self.qvel, self.ctrl = health, qpos, qvel, ctrl
        self.gains, self.memory, self.wheel_data = gains, memory, wheel_data
        self.robots, self.dt = len(scenarios), s0.simulation.timestep
        self.wheels = ctrl.shape[1] if wheel_data is not None else 0  # motors per robot
        self.hold = sensing.hold_steps(s0) if sensing.held(s0) else 0  # 0: a new torque every step
        self.noises = ([sensing.Noise(s.controller.noise_seed) for s in scenarios] if sensing.noisy(s0)
                       else None)
        self.sigma = tuple(np.array([getattr(s.controller, f) for s in scenarios]) for f in
                           ("noise_position", "noise_attitude", "noise_angular_velocity"))
        self.wheel_noises = ([sensing.WheelNoise(s.controller.noise_seed, self.wheels) for s in scenarios]
                             if self.noises is not None and self.wheels else [])
        self.sigma_wheels = np.array([s.controller.noise_wheel_speed for s in scenarios])

    def __call__(self, step: int) -> None:
        if self.hold and step % self.hold:
            return  # zero-order hold: ctrl keeps the last update's torque
        x, y, quat, w, speeds = self._measured()
        R = so3.quat_entries(*quat)
        running = np.count_nonzero(self.health.active)
        tau = self._torques(step, x, y, R, w, speeds)
        if np.count_nonzero(self.health.active) != running:
            self.health.refresh()  # only when this step failed a robot (fail() already updated active)
        self._drive(tau, w, speeds)

    def _measured(self) -> tuple[Any, Any, Any, Any, Any]:
        """x, y, the quaternion, the body angular velocity and the wheels' speeds as the law
        reads them: the state, with the sensors' noise where the scenario has it."""
        q, v = self.qpos.T, self.qvel.T
        x, y, quat, w = q[0], q[1], (q[3], q[4], q[5], q[6]), (v[3], v[4], v[5])
        speeds = v[6:6 + self.wheels]  # the wheels' speeds as measured
        if self.noises is not None:
            draws = np.stack([nz.next() for nz in self.noises], axis=1)  # (8, N)
            x, y, quat, w = sensing.perturb(x, y, quat, w, draws, self.sigma)
            if self.wheel_noises:
                wheel_draws = np.stack([nz.next() for nz in self.wheel_noises], axis=1)  # (k, N)
                speeds = speeds + self.sigma_wheels * wheel_draws
        return x, y, quat, w, speeds

    def _torques(self, step: int, x: Any, y: Any, R: Any, w: Any, speeds: Any) -> np.ndarray:
        """The law's body torques (3, N) N m, zero for the robots that failed or had failed."""
        gains, memory, robots, active = self.gains, self.memory, self.robots, self.health.active
        zero = np.zeros(robots)
        h: tuple[Any, Any, Any] = (zero, zero, zero)
        try:
            with np.errstate(all="ignore"):
                h = (wheels_math.momentum(w[0], w[1], w[2], speeds, self.wheel_data, self.wheels)
                     if self.wheel_data is not None else (zero, zero, zero))
                out = (gains.torque_batch(x, y, R, w, h) if memory is None
                       else memory.torques(x, y, R, w, gains.values, h, active))
                if len(out) != 3:
                    raise ValueError(f"{len(out)} torques")
                tau = np.stack([np.broadcast_to(np.asarray(t, dtype=float), (robots,)) for t in out])
            bad = ~np.isfinite(tau).all(axis=0) & active
        except Exception:  # noqa: BLE001 - a law that raises for some robot: find which, robot by robot
            tau, bad = self._one_by_one(step, x, y, R, w, h), np.zeros(robots, bool)
        for j in np.flatnonzero(bad):
            said = memory.refused.get(int(j)) if memory is not None else None  # a law with state's answer
            self.health.fail(np.array([j]), failure_message(gains.law.name, step * self.dt, float(x[j]),
                                                            float(y[j]), tuple(float(c[j]) for c in w),
                                                            out=said or tuple(tau[:, j].tolist())),
                             law=True)
        if not active.all():
            tau[:, ~active] = 0.0  # robots that failed stay put until the batch ends
        return tau

    def _one_by_one(self, step: int, x: Any, y: Any, R: Any, w: Any, h: Any) -> np.ndarray:
        """The torques (3, N) robot by robot, where the law raised on the arrays: a robot
        whose law raises, or does not answer three torques, stops."""
        gains, memory = self.gains, self.memory
        tau = np.zeros((3, self.robots))
        if memory is not None:
            memory.begin()
        for j in np.flatnonzero(self.health.active):
            one = Gains(law=gains.law, values=tuple(np.atleast_1d(v)[j] for v in gains.values))
            xj, yj, wj = float(x[j]), float(y[j]), tuple(float(c[j]) for c in w)
            Rj, hj = tuple(float(r[j]) for r in R), tuple(float(c[j]) for c in h)
            try:
                got = (one.torque(xj, yj, Rj, wj, hj) if memory is None
                       else memory.one(int(j), xj, yj, Rj, wj, one.values, hj))
            except Exception as exc:  # noqa: BLE001
                self.health.fail(np.array([j]), failure_message(gains.law.name, step * self.dt, xj, yj, wj,
                                                                exc=exc), law=True)
                continue
            ok = three_torques(got)
            if ok is None:
                self.health.fail(np.array([j]), failure_message(gains.law.name, step * self.dt, xj, yj, wj,
                                                                out=got), law=True)
                continue
            tau[:, j] = ok
        if memory is not None:
            memory.commit()
        return tau

    def _drive(self, tau: np.ndarray, w: Any, speeds: Any) -> None:
        """ctrl from the body torques ``tau`` (3, N): the torques themselves, or the wheels'
        motor commands as the compiled callback's drive computes them; saturated at the limit."""
        c, ctrl, active = self.ctrl.T, self.ctrl, self.health.active
        if self.wheel_data is not None:  # the law's torque through the drive, as the compiled callback has it
            k = self.wheels
            cmd = np.empty((k, self.robots))
            # the measured state: the law's w (noise included), the wheels' speeds
            wheels_math.command(tau[0], tau[1], tau[2], w[0], w[1], w[2], speeds, self.wheel_data, k, cmd)
            stopped = ~active
            for i in range(k) if stopped.any() else ():  # failed robots: each motor's zero-torque voltage
                gain = self.wheel_data[1 + wheels_math.WHEEL * i + 9]
                cmd[i, stopped] = self.qvel.T[6 + i, stopped] * gain[stopped]
            c[:] = cmd
        else:
            c[0], c[1], c[2] = tau
        if self.gains.torque_limit is not None:
            ctrl[:] = saturate(ctrl, self.gains)


class EstimatedControl:
    """Each robot's own estimator and law, as its single run's callback (:mod:`.sensed_batch`),
    for ``batch``'s robots; ``floor_friction`` is set under each robot before the forward
    that gives the estimators' gyro (the step continues from it)."""

    def __init__(self, estimates: SensedBatch, health: BatchHealth, *, batch: Any,
                 floor_friction: FloorFriction, qpos: np.ndarray, qvel: np.ndarray, ctrl: np.ndarray,
                 sensordata: np.ndarray, simtime: np.ndarray) -> None:
        self.estimates, self.health, self.batch = estimates, health, batch
        self.floor_friction = floor_friction
        self.qpos, self.qvel, self.ctrl, self.sensordata, self.simtime = qpos, qvel, ctrl, sensordata, simtime

    def __call__(self, step: int) -> None:
        if not self.estimates.due(step):
            return
        ids = np.flatnonzero(self.health.active)
        if self.estimates.updates(step):  # the gyro at this state; the accelerometer as the step left it
            if self.floor_friction:  # the step continues from these stages: its contacts' friction first
                self.floor_friction.apply(self.qpos)
            self.batch.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        for j, why in self.estimates.control(step, ids, self.qpos, self.qvel, self.sensordata, self.simtime,
                                             self.ctrl).items():
            self.health.fail(np.array([j]), why, law=True)
        self.health.refresh()
