"""The batched engine's stepping object: one batch of robots from its set-up to its result.

A :class:`BatchStepper` holds the ``mujoco.batch.Batch`` and its parts, each with one job:

* the controller (:mod:`.batch_control`): the law in Python before each step, on the numpy
  path; none where the compiled callback runs inside MuJoCo's steps (:mod:`.hook`);
* the recorder (:mod:`.batch_record`): each sample's state, its metrics, the belief;
* the health (:mod:`.batch_health`): which robots still run, and why the others stopped;
* the stepper itself: :meth:`~BatchStepper.step` (one physics step, the numpy controller
  before it) and :meth:`~BatchStepper.run` (the steps between two samples).

:meth:`~BatchStepper.samples` is the loop over the output grid: check the robots' health,
record the sample, step to the next. Where the acceleration at a sample's state comes from
depends on the integrator and the controller (see :meth:`~BatchStepper.samples`), so that
every path records the single run's numbers bit for bit.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from mujoco import batch as mjbatch

from .. import actuation
from ..control import sensing, words
from ..control.gains import Gains
from ..control.state import BatchMemory
from ..scenario import Scenario
from ..sensing import plugin
from . import contact_sensor, divergence, sensed
from .batch import BatchResult
from .batch_control import BatchControl, EstimatedControl, NumpyControl
from .batch_health import BatchHealth, CompiledStatus
from .batch_record import BatchRecorder
from .hook import control_hook
from .patches import FloorFriction
from .sensed_batch import SensedBatch


@dataclass
class BatchSetup:
    """A checked batch (:func:`.engine._prepare`): the robots' ``models`` and initial
    ``states`` (qpos, qvel), ``scratch`` an MjData of their layout, ``refused`` the robots
    whose law cannot answer at its start (index: why), the compiled ``callback`` (None: the
    numpy controller) and, for a law on the estimate in Python, the robots' ``estimates``."""

    models: list[Any]
    states: list[tuple[np.ndarray, np.ndarray]]
    scratch: Any
    refused: dict[int, str]
    callback: Any
    estimates: SensedBatch | None


class BatchStepper:
    """The robots of ``scenarios`` (N, all of one structure key) in one ``mujoco.batch``.

    Args:
      setup: what :func:`.engine._prepare` found.
      nthread: the batch's threads (0: all CPUs).
      record: keep qpos and qvel (a law on the estimate always does: its belief is judged
        against the truth).
      controls: (N, steps, 3) filled with the control of every step (numpy controller only).
    """

    def __init__(self, scenarios: list[Scenario], setup: BatchSetup, *, nthread: int, record: bool,
                 controls: np.ndarray | None) -> None:
        s0, models = scenarios[0], setup.models
        self.scenarios, self.controls, self.estimates = scenarios, controls, setup.estimates
        self.compiled = setup.callback is not None
        self.n_samples, self.steps_per_sample = s0.n_samples, s0.simulation.steps_per_sample
        self.dt = s0.simulation.timestep
        on_estimate = sensing.estimated(s0)
        # persistent: one MjData per robot, no state-row copies on every call (much faster here)
        batch = self.batch = mjbatch.Batch(models[0], nsim=len(scenarios), nthread=nthread, persistent=True)
        batch.set_models(models)
        self.qpos, self.qvel, self.ctrl = batch.bind("qpos"), batch.bind("qvel"), batch.bind("ctrl")
        self.simtime, self.qacc = batch.bind("time"), batch.bind("qacc")
        # the compiled law's words, per robot: its status, the sample's acceleration and commands
        self.userdata = batch.bind("userdata")
        self.qpos[:] = np.array([q for q, _ in setup.states])
        self.qvel[:] = np.array([v for _, v in setup.states])
        self.simtime[:] = 0.0
        estimators = self._attach_estimators(setup) if self.compiled and on_estimate else []
        gains = Gains.stack(scenarios)
        status = (CompiledStatus(self.userdata, s0.law, gains.values, plugin.of(s0) if on_estimate else None)
                  if self.compiled else None)
        self.health = BatchHealth(batch, simtime=self.simtime, qpos=self.qpos, scratch=setup.scratch,
                                  status=status)
        self.floor_friction = FloorFriction(models, scenarios)  # the friction under each robot, every step
        hold = sensing.hold_steps(s0) if sensing.held(s0) else 1
        # a law with state: one state per robot (arrays (N,)), advanced once an update (control/state.py)
        # (an estimated robot's is its own, in SensedBatch, as its single run's)
        law = s0.law
        memory = (BatchMemory(law, len(scenarios), hold * self.dt) if law.stateful and self.estimates is None
                  else None)
        self.control = None if self.compiled else self._controller(gains, memory)
        # off the plane (every robot of the batch: the ground is in structure_key): each robot's
        # contact diagnostics from its sensor, computed inside the sample's first step
        # (sim/contact_sensor.py), where it can run; else a forward of each at its samples
        self.sensor = (contact_sensor.Tables(models) if s0.ground.shapes and contact_sensor.usable(
            models[0], setup.scratch) else None)
        self.recorder = BatchRecorder(scenarios, models, self.health, force=batch.bind("actuator_force"),
                                      record=record or on_estimate, memory=memory, estimates=self.estimates,
                                      estimators=estimators, estimated=on_estimate, nthread=nthread,
                                      sensor=self.sensor)
        self.wheels = self.recorder.wheels
        self.steps = 0  # physics steps taken (the numpy controller's hold and noise count them)
        self.t_expected = 0.0  # as MuJoCo advances time: a healthy robot's clock equals it exactly
        self.pending = False  # numpy controller: ctrl already computed for the coming step
        self.next_warnings = divergence.WARNING_EVERY
        # RK4's stages overwrite the derived fields (and call the callback 4 times a step):
        # forward at each sample. Otherwise the compiled callback captures the sample's
        # acceleration inside the call that steps the whole interval (see compiled.py).
        self.forward_each = s0.simulation.integrator == "rk4"
        # (not for a law on the estimate: its belief is recorded after the sample's first step, which
        # holds the update at the sample's time, as the single run records it)
        self.capture = (self.compiled and not self.forward_each and self.steps_per_sample > 1
                        and not on_estimate)
        self.hook = (control_hook(setup.callback, capture_warnings=False, wait=True)
                     if self.compiled else contextlib.nullcontext())
        for j, why in setup.refused.items():  # a law that cannot answer, or keeps state: that robot, now
            self.health.fail(np.array([j]), why, law=True)
        self.health.refresh()

    def _attach_estimators(self, setup: BatchSetup) -> list[Any]:
        """The compiled law on the belief: each robot its own sensing buffer, in its userdata."""
        estimators = [sensed.estimator_of(s, q) for s, (q, _) in zip(self.scenarios, setup.states)]
        for j, e in enumerate(estimators):
            sensed.attach(e, setup.models[j], self.userdata[j])
        self.batch.forward()  # the IMU's first reading, as the single run has it
        return estimators

    def _controller(self, gains: Gains, memory: BatchMemory | None) -> BatchControl:
        """The Python controller: each robot's estimator and law, or the law on arrays."""
        if self.estimates is not None:
            return EstimatedControl(self.estimates, self.health, batch=self.batch,
                                    floor_friction=self.floor_friction, qpos=self.qpos, qvel=self.qvel,
                                    ctrl=self.ctrl, sensordata=self.batch.bind("sensordata"),
                                    simtime=self.simtime)
        s0 = self.scenarios[0]
        # the drive's data per robot (rows of numbers, as the numpy drive takes them)
        wheel_data = (list(np.array([actuation.of(s0).data(s) for s in self.scenarios]).T)
                      if s0.wheels is not None else None)
        return NumpyControl(self.scenarios, self.health, qpos=self.qpos, qvel=self.qvel, ctrl=self.ctrl,
                            gains=gains, memory=memory, wheel_data=wheel_data)

    def step(self, t: float) -> None:
        """One physics step of every running robot from time ``t``, the numpy controller first."""
        if not self.pending and self.control is not None:
            self.control(self.steps)
        self.pending = False
        if self.controls is not None:
            self.controls[:, self.steps] = self.ctrl
        self.steps += 1
        self.t_expected += self.dt
        if self.floor_friction:
            self.floor_friction.apply(self.qpos)
        try:
            self.batch.step(ids=self.health.ids)
        except mjbatch.SimulationError as exc:
            self.health.errors(exc, t)

    def run(self, nstep: int, t: float) -> None:
        """``nstep`` physics steps of every running robot, from time ``t``: one by one on the
        numpy path; compiled, in one call (on patches too, their friction set inside mj_step by the
        contact filter; one a call, the friction set before each, where another filter is installed)."""
        if nstep <= 0:  # one physics step per sample: nothing between samples
            return
        if not self.compiled:
            for j in range(nstep):
                self.step(t + j * self.dt)
            return
        self.steps += nstep
        for _ in range(nstep):
            self.t_expected += self.dt
        health, dt = self.health, self.dt
        with self.floor_friction.stepping() as inside:  # patches: set inside mj_step (sim/ground_step.py)
            if self.floor_friction and not inside:  # another contact filter: in Python, one step a call
                for j in range(nstep):
                    self.floor_friction.apply(self.qpos)
                    try:
                        self.batch.step(ids=health.ids)
                    except mjbatch.SimulationError as exc:
                        health.errors(exc, t + (j + 1) * dt)
                        if not health.active.any():
                            break
                health.law_status()
                return
            try:
                self.batch.step(ids=health.ids, nstep=nstep)
            except mjbatch.SimulationError as exc:
                health.errors(exc, t + nstep * dt, by=nstep > 1)
        health.law_status()

    def samples(self, progress: Callable[[float], None] | None = None) -> None:
        """The sample loop: at each sample of the grid, the robots' health, the sample, then
        the steps to the next. The acceleration at the sample's state comes from a forward
        (RK4, whose stages overwrite it, and the last sample), from the compiled callback,
        which captures it inside the call that steps the whole interval, or from the
        sample's first step; ``progress`` is told the simulated time every second."""
        S, k, dt = self.n_samples, self.steps_per_sample, self.dt
        next_report = 1.0
        if self.estimates is not None:
            # the IMU's first reading: the sensors at the start (zero control), as the single run
            self.batch.forward()
        sensor = self.sensor
        hook = contact_sensor.installed() if sensor is not None else contextlib.nullcontext(False)
        with self.hook, hook as from_sensor, np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            self.recorder.from_sensor = from_sensor
            for i in range(S):
                t_i = i * k * dt
                if i:
                    self._check(t_i, last=i == S - 1)
                if not self.health.active.any():
                    break
                if from_sensor and sensor is not None:  # the sample's first forward: its contacts
                    sensor.ask()
                if i == S - 1:
                    self._sample_forwarded(i)
                    break
                if self.forward_each:
                    self._sample_forwarded(i)
                    self.run(k, t_i)
                elif self.capture:
                    self._sample_captured(i, t_i)
                else:
                    self._sample_stepped(i, t_i)
                if progress is not None and t_i + k * dt >= next_report:
                    progress(t_i + k * dt)
                    next_report += 1.0
            self.recorder.flush()

    def _check(self, t: float, *, last: bool) -> None:
        """The robots' health at the sample at ``t``: time and finiteness, and the warning
        counters every :data:`.divergence.WARNING_EVERY` and at the last sample."""
        due = last or t + 1e-9 >= self.next_warnings
        self.health.check(self.t_expected, t, warnings=due)
        if due:
            self.next_warnings = t + divergence.WARNING_EVERY

    def _sample_forwarded(self, i: int) -> None:
        """Sample ``i`` from a forward at its state (the numpy controller's next control first:
        computed once, for its noise draws); MuJoCo's actuator_force is then the sample's."""
        q_i, v_i = self.qpos.copy(), self.qvel.copy()
        if self.control is not None:
            self.control(self.steps)  # the control of the coming step, computed once (noise draws)
            self.pending = True
        if self.floor_friction:  # as the single run: the friction under each ball first (the filter
            self.floor_friction.apply(self.qpos)  # is held outside the steps; it set the last step's)
        self.batch.forward(ids=self.health.ids)
        self.recorder.at_sample = None
        self.health.law_status()  # the law at this sample's state (compiled): a failure stops it here
        self.recorder.sample(i, q_i, v_i, self.qacc[:, 0:3])

    def _sample_captured(self, i: int, t: float) -> None:
        """Sample ``i``, the compiled callback capturing its acceleration (and the motors'
        commands) inside the call that steps the interval from ``t``."""
        q_i, v_i = self.qpos.copy(), self.qvel.copy()
        self.userdata[:, 0] = 1.0
        self.run(self.steps_per_sample, t)
        if self.wheels:
            self.recorder.at_sample = self.userdata[:, words.CTRL_AT:words.CTRL_AT + self.wheels].copy()
        self.recorder.sample(i, q_i, v_i, self.userdata[:, 1:4])

    def _sample_stepped(self, i: int, t: float) -> None:
        """Sample ``i`` after the interval's first step, which leaves qacc the acceleration at
        the sample's state (and ctrl the command of that step), then the interval's other steps."""
        q_i, v_i = self.qpos.copy(), self.qvel.copy()
        self.run(1, t)
        if self.wheels:
            self.recorder.at_sample = self.ctrl.copy()
        self.recorder.sample(i, q_i, v_i, self.qacc[:, 0:3])
        self.run(self.steps_per_sample - 1, t + self.dt)

    def result(self, *, wall_time_s: float, setup_s: float) -> BatchResult:
        """The batch's :class:`BatchResult` once :meth:`samples` ran."""
        s0, rec, health = self.scenarios[0], self.recorder, self.health
        return BatchResult(
            t=s0.sample_times, qpos=rec.qpos, qvel=rec.qvel, final_angular_velocity=self.qvel[:, 3:6].copy(),
            law_state=rec.law_state, diverged=health.diverged, law_failed=health.law_failed.tolist(),
            wall_time_s=wall_time_s, setup_s=setup_s, steps=(s0.n_samples - 1) * self.steps_per_sample,
            wheels=rec.wheel_rows(self.scenarios), belief=rec.belief, **rec.out,
        )
