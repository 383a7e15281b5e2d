"""What the batched engine keeps of each sample: the metrics, and on request the states.

:class:`BatchRecorder` takes each sample's state and the centre's acceleration as the
stepping loop hands them over (:meth:`~BatchRecorder.sample`), buffers up to
:data:`BLOCK` samples and computes their metrics together (:meth:`~BatchRecorder.flush`,
:func:`.batch_metrics.sample_metrics`: few numpy calls), with the friction under each robot
on patches and MuJoCo's own contacts for robots with obstacles or bumps: read from their
contact sensor, which the steps fill (:mod:`.contact_sensor`), or, where it is not installed,
from a forward of each at its samples (:func:`.shaped_diagnostics.blocks`). A robot that had
stopped by a sample has NaN there.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from .. import ground
from ..actuation import motors, wheels
from ..control.state import BatchMemory
from ..scenario import Scenario
from . import contact_sensor, sensed, shaped_diagnostics
from .batch import METRICS
from .batch_health import BatchHealth
from .batch_metrics import sample_metrics
from .patches import FloorFriction
from .sensed_batch import SensedBatch

BLOCK = 64  # samples whose metrics are computed together


class BatchRecorder:
    """The samples of the robots of ``scenarios`` (N, compiled into ``models``), S of them.

    Args:
      health: which robots run (a stopped robot's samples are NaN).
      force: the batch's bound actuator_force (N, nu) (wheeled robots: the motors' torques).
      record: keep qpos and qvel (N, S, nq), (N, S, nv); a law with state's state too.
      memory, estimates, estimators: where a law's state and a robot's belief are read
        (None, None, []: a law without state on the truth).
      estimated: the law reads the estimate: keep each robot's belief (N, S, BELIEF).
      sensor: the shaped robots' contact sensors (:class:`.contact_sensor.Tables`, in the order
        of the robots with obstacles or bumps), where their models carry it; None: a forward
        of each at its samples.
    """

    def __init__(self, scenarios: list[Scenario], models: list[Any], health: BatchHealth, *,
                 force: np.ndarray, record: bool, memory: BatchMemory | None, estimates: SensedBatch | None,
                 estimators: list[Any], estimated: bool, nthread: int = 0,
                 sensor: contact_sensor.Tables | None = None) -> None:
        s0, robots, samples = scenarios[0], len(scenarios), scenarios[0].n_samples
        nq, nv = models[0].nq, models[0].nv
        self.health, self.force, self.memory, self.estimates, self.estimators = (
            health, force, memory, estimates, estimators)
        self.nthread = nthread  # the threads of the shaped robots' compiled diagnostics (0: the CPUs)
        self.out = {name: np.full((robots, samples), np.nan) for name in METRICS}
        self.qpos = np.full((robots, samples, nq), np.nan) if record else None
        self.qvel = np.full((robots, samples, nv), np.nan) if record else None
        self.belief = np.full((robots, samples, sensed.BELIEF), np.nan) if estimated else None
        law = s0.law
        self.law_state = (np.full((robots, samples, len(law.state_names)), np.nan) if record and law.stateful
                          else None)
        self._floors(scenarios, models)
        self.wheels = models[0].nu if s0.wheels is not None else 0  # motors per robot
        if self.wheels:
            self.motor = np.array([wheels.motors(s) for s in scenarios]).T[:, :, None]  # (3, N, 1)
            self.wheel_torque = np.full((robots, samples, self.wheels), np.nan)  # the motors' at the samples
            self.wheel_speed = np.full((robots, samples, self.wheels), np.nan)
        # the motors' commands at the sample's state, where no forward computed the force (the loop sets it)
        self.at_sample: np.ndarray | None = None
        block = max(1, min(samples, BLOCK))
        self.buf_q, self.buf_v = np.empty((block, robots, nq)), np.empty((block, robots, nv))
        self.buf_a, self.buf_dead = np.empty((block, robots, 3)), np.empty((block, robots), bool)
        self.buf_i: list[int] = []
        # off the plane: the diagnostics each shaped robot's sensor computed at each sample,
        # (block, shaped, 6); the stepper sets from_sensor while the sensor is installed
        if sensor is not None and not len(sensor.words) == len(self.shaped_rows) == robots:
            raise ValueError("contact sensors are for a batch whose robots all have obstacles or bumps")
        self.sensor, self.from_sensor = sensor, False
        self.buf_c = np.empty((block, len(self.shaped_rows), shaped_diagnostics.NOUT))

    def _floors(self, scenarios: list[Scenario], models: list[Any]) -> None:
        """What the metrics need of each robot and its floor, arrays (N,)."""
        self.mu = np.array([s.contact.friction for s in scenarios])
        self.patches = [(j, s.ground.patches) for j, s in enumerate(scenarios) if s.ground.patches]
        # robots with obstacles or bumps: their contact measures from their sensor, or a forward
        # of their own model (its data and friction made on first use: shaped())
        self.shaped_rows = [j for j, s in enumerate(scenarios) if s.ground.shapes]
        self._shaped_of = [(j, models[j], scenarios[j]) for j in self.shaped_rows]
        self._shaped: list[tuple[int, Any, Any, FloorFriction]] | None = None
        self.g = np.array([s.simulation.gravity for s in scenarios])
        self.radius = np.array([s.robot.radius for s in scenarios])
        self.weight = np.array([s.robot.mass for s in scenarios]) * self.g  # N
        self.spin_rate = np.array([s.spin_rate for s in scenarios])  # what each robot's law claims
        sloped = any(s.ground.tilted is not None for s in scenarios)
        # (N, 3) the floors' normals; None: every floor level
        self.normal = np.array([s.ground.normal for s in scenarios]) if sloped else None

    def shaped(self) -> list[tuple[int, Any, Any, FloorFriction]]:
        """The robots with obstacles or bumps, each (j, model, an MjData of its own, its friction),
        for a forward at their samples (:func:`.shaped_diagnostics.blocks`); made on first use."""
        if self._shaped is None:
            self._shaped = [(j, m, mujoco.MjData(m), FloorFriction([m], [s])) for j, m, s in self._shaped_of]
        return self._shaped

    def delivered(self, speeds: np.ndarray) -> np.ndarray:
        """(N, k) N m: the motors' torques at the sample: MuJoCo's own where it forwarded the
        state (RK4), else its affine DC motor on the command the law gave there (captured by
        the compiled callback, or the numpy controller's), the same formula, bit for bit;
        ``speeds`` (N, k) rad/s the wheels'."""
        if self.at_sample is None:
            return self.force.copy()
        c = self.at_sample
        gain, bias, limit = self.motor
        return np.where(limit > 0, np.clip(gain * np.clip(c, -1.0, 1.0) + bias * speeds, -limit, limit),
                        gain * c)

    def sample(self, i: int, q: np.ndarray, v: np.ndarray, acc: np.ndarray) -> None:
        """Sample ``i``: qpos (N, nq), qvel (N, nv) and the centre's acceleration (N, 3) m/s^2."""
        active = self.health.active
        j = len(self.buf_i)
        self.buf_q[j], self.buf_v[j], self.buf_a[j], self.buf_dead[j] = q, v, acc, ~active
        if self.from_sensor and self.sensor is not None:  # what the sample's first forward computed
            self.buf_c[j] = self.sensor.answers()
            missed = np.flatnonzero(self.sensor.unanswered() & active)  # (every robot is shaped)
            if missed.size:  # (other code took the sensor callback's slot since): a forward of each
                shaped = self.shaped()
                diags = shaped_diagnostics.blocks([shaped[r] for r in missed], q[None], v[None],
                                                  nthread=self.nthread)
                for r, diag in zip(missed, diags):
                    self.buf_c[j, r] = diag[0]
        self.buf_i.append(i)
        if self.qpos is not None and self.qvel is not None:
            self.qpos[:, i], self.qvel[:, i] = q, v
        # a law with state: the state the torque in force was computed with
        if self.law_state is not None and self.memory is not None:
            self.law_state[:, i] = np.stack(self.memory.used, axis=1)
        elif self.law_state is not None and self.estimates is not None:
            for r in np.flatnonzero(active):
                self.law_state[r, i] = self.estimates.memories[int(r)].used  # type: ignore[union-attr]
        if self.belief is not None:  # what each robot believes, from its Python estimator or its buffer
            for r in np.flatnonzero(active):
                self.belief[r, i] = (self.estimates.belief(int(r)) if self.estimates is not None
                                     else sensed.belief_row(self.estimators[int(r)]))
        if self.wheels:  # what the motors delivered at the sample's state, and the wheels' speeds
            k = self.wheels
            self.wheel_torque[:, i], self.wheel_speed[:, i] = self.delivered(v[:, 6:6 + k]), v[:, 6:6 + k]
            self.wheel_torque[~active, i] = np.nan
        if len(self.buf_i) == len(self.buf_q):
            self.flush()

    def flush(self) -> None:
        """Metrics of the buffered samples, arrays (B, N) over B samples and N robots."""
        if not self.buf_i:
            return
        B, idx, mu = len(self.buf_i), np.array(self.buf_i), self.mu
        buf_q, buf_v = self.buf_q, self.buf_v
        mu_b = np.broadcast_to(mu, (B, len(mu))).copy() if self.patches else mu
        for j, p in self.patches:  # the friction under each robot at each sample
            mu_b[:, j] = ground.friction_at(buf_q[:B, j, 0:2], p, mu[j])
        res = sample_metrics(buf_q[:B], buf_v[:B], self.buf_a[:B], radius=self.radius, mu=mu_b, g=self.g,
                             spin_rate=self.spin_rate, normal=self.normal)
        if self.from_sensor:  # (B, shaped, 6) from the steps, else a forward of each at its samples
            diags = [self.buf_c[:B, r] for r in range(len(self.shaped_rows))]
        elif self.shaped_rows:
            diags = shaped_diagnostics.blocks(self.shaped(), buf_q[:B], buf_v[:B], nthread=self.nthread)
        else:
            diags = []
        for j, diag in zip(self.shaped_rows, diags):  # off the plane: MuJoCo's contacts, as the single run
            res["friction_utilization"][:, j], res["slip_speed"][:, j] = diag[:, 2], diag[:, 3]
            res["penetration"][:, j] = diag[:, 4]
            res["normal_force_over_weight"][:, j] = diag[:, 0] / self.weight[j]
        for name, arr in res.items():
            arr[self.buf_dead[:B]] = np.nan
            self.out[name][:, idx] = arr.T
        self.buf_i.clear()

    def wheel_rows(self, scenarios: list[Scenario]) -> list[dict]:
        """Each robot's wheels' summary (:func:`~spherebot_mj.actuation.motors.summary`); [] without
        wheels."""
        if not self.wheels:
            return []
        tau_s, w0 = motors.limits(scenarios)
        t = scenarios[0].sample_times
        return [motors.summary(t, self.wheel_speed[j], self.wheel_torque[j], float(tau_s[j]), float(w0[j]))
                for j in range(len(scenarios))]
