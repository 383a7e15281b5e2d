"""The sweep engine: many robots stepped at once by ``mujoco.batch`` on its threads.

The ways to run the controller, each giving the single-run path's trajectories
(:mod:`spherebot_mj.sim.closed_loop`) bit for bit where they apply:

* compiled (the default for a law numba compiles, without a controller rate or noise): the
  C callback of :mod:`spherebot_mj.control.compiled` is ``mjcb_control``, so MuJoCo runs the
  controller inside every step on the batch's threads, at every RK4 stage too, and
  the batch steps a whole sample interval per call. Bit-identical to the single-run
  path for every integrator.
  A law on the estimate (``[sensing] state = "estimated"``, body torques) runs compiled
  too (:mod:`spherebot_mj.control.compiled_sensed`), each robot its own sensing buffer
  (:mod:`spherebot_mj.sensing.buffer`) pointed at by its ``userdata``.
* numpy (a controller rate or noise, a law numba cannot compile, or ``use_compiled=False``):
  ``mujoco.batch``
  refuses Python callbacks, so before every step the engine reads all robots' qpos
  and qvel, evaluates the scenario's law on arrays,
  with the same arithmetic as the single-run callback, and writes ctrl. Where the
  integrator calls the controller once per step (euler, implicitfast, implicit) that
  is bit-identical to the single-run path; RK4 calls the callback at its 4 stages,
  while this holds the control over each step: the difference is first order in the
  timestep (measured on paper-a at 1 ms: about 1.4e-3 in qpos during the first
  seconds; see tests/test_engine.py). With a controller rate or noise
  (:mod:`spherebot_mj.control.sensing`) both paths hold the control over each update, and
  agree bit for bit for every integrator. So does a law with state (:mod:`spherebot_mj.control.state`):
  held, each robot's state its own array entry, advanced once an update.
* estimated (``[sensing] state = "estimated"``): each robot's own estimator and the single run's
  callback, in Python between steps (:mod:`spherebot_mj.sim.sensed_batch`), bit for bit with
  the single run for every integrator.

Contact diagnostics without per-robot MjData: the contact force is m (a - g)
(actuators apply pure torques), so friction utilization is |a_xy| / (mu (a_z + g))
with a the centre's acceleration; the slip is that of the shell's material point
at MuJoCo's sphere-plane contact point, midway into the overlap.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from mujoco import batch as mjbatch

from .. import actuation, ground, measures, so3
from ..actuation import wheels, wheels_math
from ..control import compiled, compiled_sensed, sensing
from ..control.gains import Gains, saturate
from ..control.law import check_start, failure_message, three_torques
from ..control.state import BatchMemory
from ..errors import LawError
from ..scenario import Scenario
from ..sensing import plugin
from . import divergence, sensed, shaped_diagnostics
from .hook import control_hook
from .model import compile_model, initial_state
from .patches import FloorFriction
from .sensed_batch import SensedBatch


def structure_key(s: Scenario) -> tuple:
    """Scenarios with equal keys can share one batch (same step count and MjData layout)."""
    sim, con = s.simulation, s.contact
    return (sim.timestep, sim.integrator, s.n_samples, sim.steps_per_sample, con.condim, con.cone,
            sensing.held(s), sensing.hold_steps(s), sensing.noisy(s), sensing.estimated(s),
            s.controller.law, s.law.fingerprint,
            plugin.of(s).fingerprint,  # the estimator's code: a batch runs one
            actuation.of(s).plan(s),
            (len(s.ground.patches), len(s.ground.obstacles), tuple(s.bumps),  # the ground's geoms (and mesh)
             s.ground.heightfield, s.ground.heightfield_size))


@dataclass
class BatchResult:
    """Per-robot results on the output grid. Arrays (N, S) over N robots and S samples."""

    t: np.ndarray
    qpos: np.ndarray | None  # (N, S, 7) when recorded
    qvel: np.ndarray | None  # (N, S, 6)
    position_error: np.ndarray
    spin_error: np.ndarray
    los_tilt_deg: np.ndarray
    slip_speed: np.ndarray
    friction_utilization: np.ndarray
    final_angular_velocity: np.ndarray  # (N, 3)
    law_state: np.ndarray | None = None  # (N, S, n) a law with state's, when recorded (control/state.py)
    # the deepest penetration (m) and the contacts' normal force over the weight, for the
    # contact-artefact verdict (checks/artefacts.py); None from an engine that has none
    penetration: np.ndarray | None = None
    normal_force_over_weight: np.ndarray | None = None
    diverged: list[str | None] = field(default_factory=list)  # why it stopped, per robot (None: ran)
    law_failed: list[bool] = field(default_factory=list)  # it stopped because its law failed
    wheels: list[dict] = field(default_factory=list)  # per robot, its wheels' summary (wheeled robots)
    belief: np.ndarray | None = None  # (N, S, sensed.BELIEF): the estimated robots' belief (and qpos, qvel)
    wall_time_s: float = 0.0
    setup_s: float = 0.0  # compiling and settling the robots on the floor
    steps: int = 0  # physics steps per robot

    def __post_init__(self) -> None:
        if len(self.law_failed) != len(self.diverged):
            self.law_failed = [False] * len(self.diverged)


def sample_metrics(q: np.ndarray, v: np.ndarray, acc: np.ndarray, *, radius: np.ndarray,
                   mu: np.ndarray, g: np.ndarray, spin_rate: np.ndarray,
                   normal: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The per-sample metrics of a batch, arrays (..., N) over N robots, from qpos (..., N, 7),
    qvel (..., N, 6) and the centre's acceleration (..., N, 3) m/s^2; ``radius`` (m), ``mu``,
    ``g`` (m/s^2) and ``spin_rate`` (rad/s) are (N,), ``normal`` (N, 3) the floors' normals
    (None: every floor level). The single run's formulas (:mod:`spherebot_mj.measures`); slip
    (m/s) and friction utilization from the state and the acceleration (see the module's
    docstring), NaN where the ball is off the floor; the ``penetration`` into the floor (m, 0 off
    it) and the contact's ``normal_force_over_weight`` (the centre's acceleration and gravity:
    all the external force but gravity is the contact's; 0 off the floor), which a single run
    reads from MuJoCo's contacts (:mod:`.diagnostics`)."""
    R = so3.quat_to_matrix(q[..., 3:7])  # as the trajectory of a single run has it
    spatial = measures.spatial_angular_velocity(R, v[..., 3:6])
    if normal is not None:
        return _sloped_metrics(q, v, acc, R, spatial, radius=radius, mu=mu, g=g, spin_rate=spin_rate,
                               n=normal)
    z = q[..., 2]
    res = {"position_error": measures.position_error(q[..., 0:2]),  # the metrics' formulas
           "spin_error": measures.spin_error(R, v[..., 3:6], spin_rate),
           "los_tilt_deg": measures.los_tilt_deg(R)}
    h = 0.5 * (z + radius)  # centre to MuJoCo's contact point, which is midway in
    sx, sy = v[..., 0] - h * spatial[..., 1], v[..., 1] + h * spatial[..., 0]
    res["slip_speed"] = np.where(z < radius, np.hypot(sx, sy), np.nan)  # NaN: airborne
    normal = acc[..., 2] + g  # per unit mass; <= 0: off the floor, utilization undefined
    res["penetration"] = np.maximum(radius - z, 0.0)
    res["normal_force_over_weight"] = np.where(z < radius, np.maximum(normal, 0.0), 0.0) / g
    normal = np.where((normal > 0) & (z < radius), normal, np.nan)
    res["friction_utilization"] = np.hypot(acc[..., 0], acc[..., 1]) / (mu * normal)
    return res


def _sloped_metrics(q: np.ndarray, v: np.ndarray, acc: np.ndarray, R: np.ndarray, spatial: np.ndarray, *,
                    radius: np.ndarray, mu: np.ndarray, g: np.ndarray, spin_rate: np.ndarray,
                    n: np.ndarray) -> dict[str, np.ndarray]:
    """:func:`sample_metrics` on floors of normals ``n`` (N, 3) through the origin: the same
    formulas with e3 replaced by n (on a level floor they are the level ones)."""
    res = {"position_error": measures.position_error(q[..., 0:2], n),
           "spin_error": measures.spin_error(R, v[..., 3:6], spin_rate),
           "los_tilt_deg": measures.los_tilt_deg(R)}
    d = np.einsum("...i,...i->...", q[..., 0:3], n)  # the centre's distance from the plane
    h = 0.5 * (d + radius)  # centre to MuJoCo's contact point, midway into the overlap
    u = v[..., 0:3] - h[..., None] * np.cross(spatial, n)  # the shell's point there
    u = u - np.einsum("...i,...i->...", u, n)[..., None] * n
    res["slip_speed"] = np.where(d < radius, np.linalg.norm(u, axis=-1), np.nan)
    F = acc + g[:, None] * np.array([0.0, 0.0, 1.0])  # the contact force per unit mass
    fn = np.einsum("...i,...i->...", F, n)
    ft = np.linalg.norm(F - fn[..., None] * n, axis=-1)
    res["penetration"] = np.maximum(radius - d, 0.0)
    res["normal_force_over_weight"] = np.where(d < radius, np.maximum(fn, 0.0), 0.0) / g
    fn = np.where((fn > 0) & (d < radius), fn, np.nan)
    res["friction_utilization"] = ft / (mu * fn)
    return res


def simulate_batch(
    scenarios: list[Scenario],
    *,
    nthread: int = 0,
    record: bool = False,
    progress: Callable[[float], None] | None = None,
    controls: np.ndarray | None = None,
    use_compiled: bool | None = None,
) -> BatchResult:
    """Run the MuJoCo closed loop of every scenario (all of one :func:`structure_key`).

    Args:
      nthread: threads of ``mujoco.batch`` (0: all CPUs); results do not depend on it.
      record: also return qpos and qvel on the grid (memory N x S x 13 floats).
      controls: an (N, steps, 3) array to fill with the torques applied at every step (to
        replay them open loop, as scripts/bench_throughput.py does); numpy controller only.
      use_compiled: the compiled controller (see the module's docstring); None: wherever
        it applies.
    """
    start = time.perf_counter()
    keys = {structure_key(s) for s in scenarios}
    if len(keys) != 1:
        raise ValueError("scenarios of one batch must share timestep, integrator, duration, "
                         f"sample rate, condim, cone, controller rate/noise and law; got {len(keys)} kinds")
    s0 = scenarios[0]
    # the law on the belief: compiled_sensed's callback where it applies, else each robot's Python
    # estimator between steps (sim/sensed_batch.py); both bit for bit with the single run
    on_estimate = sensing.estimated(s0)
    n, S, k = len(scenarios), s0.n_samples, s0.simulation.steps_per_sample
    law = s0.law
    fitting = compiled_sensed if on_estimate else compiled  # the compiled callback of this batch's law
    if use_compiled and (controls is not None or not fitting.eligible(s0)):
        raise ValueError("the compiled controller runs a law without rate or noise, "
                         "and records no controls: pass use_compiled=False")
    refused = {}  # robots whose law cannot answer at its start, or keeps state
    for j, s in enumerate(scenarios):
        try:
            check_start(s.law, s)
        except LawError as exc:
            refused[j] = str(exc)
    models = [compile_model(s) for s in scenarios]
    scratch = mujoco.MjData(models[0])  # each robot's data is copied here to read its warnings
    first = 0
    if use_compiled is None:
        use_compiled = controls is None and len(refused) < n and fitting.usable(s0, models[0], scratch)
        first = 1  # usable() checked the first model, and the data layout
    act = actuation.of(s0)
    plan = act.plan(s0)  # the same for every robot of a batch (structure_key)
    if use_compiled and on_estimate:
        for m in models[first:]:
            compiled_sensed.check(m, scratch if first == 0 else None, nvalues=len(law.params))
    elif use_compiled:
        for s, m in zip(scenarios[first:], models[first:]):
            compiled.check(m, scratch if first == 0 else None, nvalues=len(law.params), plan=plan,
                           ndata=len(act.data(s)))
    states = [initial_state(s, m) for s, m in zip(scenarios, models)]
    # robots whose law reads the estimate, not compiled: one estimator each, on the Python path
    estimates = (SensedBatch(scenarios, models, np.array([q for q, _ in states]))
                 if on_estimate and not use_compiled else None)
    record = record or on_estimate  # the belief is judged against the true trajectory
    if use_compiled:  # compiled once per law and process (about 0.6 s), part of the set-up
        callback = (compiled_sensed.callback(law, plugin.of(s0)) if on_estimate
                    else compiled.callback(law, plan))
    setup_s = time.perf_counter() - start
    # persistent: one MjData per robot, no state-row copies on every call (much faster here)
    b = mjbatch.Batch(models[0], nsim=n, nthread=nthread, persistent=True)
    b.set_models(models)
    qpos, qvel, ctrl, simtime = b.bind("qpos"), b.bind("qvel"), b.bind("ctrl"), b.bind("time")
    qacc = b.bind("qacc")
    sensordata = b.bind("sensordata") if estimates is not None else None
    qpos[:] = np.array([q for q, _ in states])
    qvel[:] = np.array([v for _, v in states])
    simtime[:] = 0.0
    estimators = []  # the law on the belief: each robot its own sensing buffer, in its userdata
    if use_compiled and on_estimate:
        estimators = [sensed.estimator_of(s, q) for s, (q, _) in zip(scenarios, states)]
        mine = b.bind("userdata")
        for j, e in enumerate(estimators):
            sensed.attach(e, models[j], mine[j])
        b.forward()  # the IMU's first reading, as the single run has it
    gains = Gains.stack(scenarios)
    mu = np.array([s.contact.friction for s in scenarios])
    patches = [(j, s.ground.patches) for j, s in enumerate(scenarios) if s.ground.patches]
    floor_friction = FloorFriction(models, scenarios)  # set under each robot before every step
    # robots with obstacles or bumps: their contact measures from a forward of their own model
    shaped = [(j, models[j], mujoco.MjData(models[j]), FloorFriction([models[j]], [s]))
              for j, s in enumerate(scenarios) if s.ground.shapes]
    g = np.array([s.simulation.gravity for s in scenarios])
    radius = np.array([s.robot.radius for s in scenarios])
    weight = np.array([s.robot.mass for s in scenarios]) * g  # N
    spin_rate = np.array([s.spin_rate for s in scenarios])  # what each robot's law claims
    sloped = any(s.ground.tilted is not None for s in scenarios)
    normal = np.array([s.ground.normal for s in scenarios]) if sloped else None  # (N, 3); None: level
    dt = s0.simulation.timestep
    out = {name: np.full((n, S), np.nan) for name in
           ("position_error", "spin_error", "los_tilt_deg", "slip_speed", "friction_utilization",
            "penetration", "normal_force_over_weight")}
    nq, nv, nu = models[0].nq, models[0].nv, models[0].nu
    wheeled = s0.wheels is not None
    k_w = nu if wheeled else 0
    rec_q = np.full((n, S, nq), np.nan) if record else None
    rec_v = np.full((n, S, nv), np.nan) if record else None
    rec_b = np.full((n, S, sensed.BELIEF), np.nan) if on_estimate else None
    if wheeled:  # the drive's data per robot (rows of numbers, as the numpy drive takes them)
        wheel_data = list(np.array([act.data(s) for s in scenarios]).T)
        tau_s, w0 = wheels.limits(scenarios)
        wheel_q = np.full((n, S, k_w), np.nan)  # the motors' torques at the samples
        wheel_W = np.full((n, S, k_w), np.nan)
    diverged: list[str | None] = [None] * n
    law_failed = np.zeros(n, bool)  # the reason is the law's failure, not the physics'
    active = np.ones(n, bool)

    held = sensing.held(s0)  # the same for every robot of a batch (structure_key)
    hold = sensing.hold_steps(s0) if held else 1
    noises = [sensing.Noise(s.controller.noise_seed) for s in scenarios] if sensing.noisy(s0) else None
    sigma = tuple(np.array([getattr(s.controller, f) for s in scenarios]) for f in
                  ("noise_position", "noise_attitude", "noise_angular_velocity"))
    wheel_noises = ([sensing.WheelNoise(s.controller.noise_seed, k_w) for s in scenarios]
                    if noises is not None and wheeled else [])
    sigma_w = np.array([s.controller.noise_wheel_speed for s in scenarios])
    # a law with state: one state per robot (arrays (N,)), advanced once an update (control/state.py)
    # (an estimated robot's is its own, in SensedBatch, as its single run's)
    memory = BatchMemory(law, n, hold * dt) if law.stateful and estimates is None else None
    rec_z = np.full((n, S, len(law.state_names)), np.nan) if record and law.stateful else None

    def control() -> None:
        if estimates is not None:
            estimated_control()
            return
        if held and counter[0] % hold:
            return  # zero-order hold: ctrl keeps the last update's torque
        q, v = qpos.T, qvel.T
        x, y, quat, w = q[0], q[1], (q[3], q[4], q[5], q[6]), (v[3], v[4], v[5])
        Wm = v[6:6 + k_w]  # the wheels' speeds as measured
        if noises is not None:
            n_ = np.stack([nz.next() for nz in noises], axis=1)  # (8, N)
            x, y, quat, w = sensing.perturb(x, y, quat, w, n_, sigma)
            if wheel_noises:
                m_ = np.stack([nz.next() for nz in wheel_noises], axis=1)  # (k, N)
                Wm = Wm + sigma_w * m_
        R = so3.quat_entries(*quat)
        running = int(active.sum())
        zero = np.zeros(n)
        h: tuple[Any, Any, Any] = (zero, zero, zero)
        try:
            with np.errstate(all="ignore"):
                h = (wheels_math.momentum(w[0], w[1], w[2], Wm, wheel_data, k_w) if wheeled
                     else (zero, zero, zero))
                out = (gains.torque_batch(x, y, R, w, h) if memory is None
                       else memory.torques(x, y, R, w, gains.values, h, active))
                if len(out) != 3:
                    raise ValueError(f"{len(out)} torques")
                tau = np.stack([np.broadcast_to(np.asarray(t, dtype=float), (n,)) for t in out])
            bad = ~np.isfinite(tau).all(axis=0) & active
        except Exception:  # noqa: BLE001 - a law that raises for some robot: find which, robot by robot
            tau, bad = np.zeros((3, n)), np.zeros(n, bool)
            if memory is not None:
                memory.begin()
            for j in np.flatnonzero(active):
                one = Gains(law=gains.law, values=tuple(np.atleast_1d(v)[j] for v in gains.values))
                xj, yj, wj = float(x[j]), float(y[j]), tuple(float(c[j]) for c in w)
                Rj, hj = tuple(float(r[j]) for r in R), tuple(float(c[j]) for c in h)
                try:
                    got = (one.torque(xj, yj, Rj, wj, hj) if memory is None
                           else memory.one(int(j), xj, yj, Rj, wj, one.values, hj))
                except Exception as exc:  # noqa: BLE001
                    fail(np.array([j]), failure_message(gains.law.name, counter[0] * dt, xj, yj, wj,
                                                        exc=exc), law=True)
                    continue
                ok = three_torques(got)
                if ok is None:
                    fail(np.array([j]), failure_message(gains.law.name, counter[0] * dt, xj, yj, wj,
                                                        out=got), law=True)
                    continue
                tau[:, j] = ok
            if memory is not None:
                memory.commit()
        for j in np.flatnonzero(bad):
            said = memory.refused.get(int(j)) if memory is not None else None  # a law with state's answer
            fail(np.array([j]), failure_message(gains.law.name, counter[0] * dt, float(x[j]), float(y[j]),
                                                tuple(float(c[j]) for c in w),
                                                out=said or tuple(tau[:, j].tolist())),
                 law=True)
        if not active.all():
            tau[:, ~active] = 0.0  # robots that failed stay put until the batch ends
        if int(active.sum()) != running:
            refresh()  # only when this step failed a robot (fail() already updated active)
        c = ctrl.T
        if wheeled:  # the law's torque through the drive, as the compiled callback runs it
            cmd = np.empty((k_w, n))
            # the measured state: the law's w (noise included), the wheels' speeds
            wheels_math.command(tau[0], tau[1], tau[2], w[0], w[1], w[2], Wm, wheel_data, k_w, cmd)
            for i in range(k_w):  # robots that failed: each motor's zero-torque voltage, as compiled
                idle = v[6 + i] * wheel_data[1 + wheels_math.WHEEL * i + 9]
                cmd[i, ~active] = idle[~active]
            c[:] = cmd
        else:
            c[0], c[1], c[2] = tau
        if gains.torque_limit is not None:
            ctrl[:] = saturate(ctrl, gains)

    def estimated_control() -> None:
        """Each robot's own estimator and law, as its single run's callback (sim/sensed_batch.py)."""
        if sensordata is None or estimates is None or not estimates.due(counter[0]):
            return
        ids = np.flatnonzero(active)
        if estimates.updates(counter[0]):  # the gyro at this state; the accelerometer as the step left it
            if floor_friction:  # the step continues from these stages: its contacts' friction first
                floor_friction.apply(qpos)
            b.forward(ids=ids, stage=mujoco.mjtStage.mjSTAGE_VEL)
        for j, why in estimates.control(counter[0], ids, qpos, qvel, sensordata, simtime, ctrl).items():
            fail(np.array([j]), why, law=True)
        refresh()

    block = max(1, min(S, 64))  # samples whose metrics are computed together (few numpy calls)
    buf_q, buf_v, buf_a = np.empty((block, n, nq)), np.empty((block, n, nv)), np.empty((block, n, 3))
    buf_dead = np.empty((block, n), bool)
    buf_i: list[int] = []
    force = b.bind("actuator_force")
    motor = np.array([wheels.motors(s) for s in scenarios]).T[:, :, None] if wheeled else None  # (3, N, 1)
    at_sample = [None]  # the motors' commands at the sample's state, where no forward computed force

    def delivered(W: np.ndarray) -> np.ndarray:
        """(N, k) N m: the motors' torques at the sample: MuJoCo's own where it forwarded the
        state (RK4), else its affine DC motor on the command the law gave there (captured by
        the compiled callback, or the numpy controller's), the same formula, bit for bit."""
        if at_sample[0] is None:
            return force.copy()
        c = at_sample[0]
        gain, bias, limit = motor
        return np.where(limit > 0, np.clip(gain * np.clip(c, -1.0, 1.0) + bias * W, -limit, limit), gain * c)

    def sample(i: int, q: np.ndarray, v: np.ndarray, acc: np.ndarray) -> None:
        j = len(buf_i)
        buf_q[j], buf_v[j], buf_a[j], buf_dead[j] = q, v, acc, ~active
        buf_i.append(i)
        if rec_q is not None and rec_v is not None:
            rec_q[:, i], rec_v[:, i] = q, v
        if rec_z is not None and memory is not None:  # the state the torque in force was computed with
            rec_z[:, i] = np.stack(memory.used, axis=1)
        elif rec_z is not None and estimates is not None:
            for r in np.flatnonzero(active):
                rec_z[r, i] = estimates.memories[int(r)].used  # type: ignore[union-attr]
        if rec_b is not None:  # what each robot believes, from its Python estimator or its buffer
            for r in np.flatnonzero(active):
                rec_b[r, i] = (estimates.belief(int(r)) if estimates is not None
                               else sensed.belief_row(estimators[int(r)]))
        if wheeled:  # what the motors delivered at the sample's state, and the wheels' speeds
            wheel_q[:, i], wheel_W[:, i] = delivered(v[:, 6:6 + k_w]), v[:, 6:6 + k_w]
            wheel_q[~active, i] = np.nan
        if len(buf_i) == block:
            flush()

    def flush() -> None:
        """Metrics of the buffered samples, arrays (B, N) over B samples and N robots."""
        if not buf_i:
            return
        B, idx = len(buf_i), np.array(buf_i)
        mu_b = np.broadcast_to(mu, (B, n)).copy() if patches else mu
        for j, p in patches:  # the friction under each robot at each sample
            mu_b[:, j] = ground.friction_at(buf_q[:B, j, 0:2], p, mu[j])
        res = sample_metrics(buf_q[:B], buf_v[:B], buf_a[:B], radius=radius, mu=mu_b, g=g,
                             spin_rate=spin_rate, normal=normal)
        diags = shaped_diagnostics.blocks(shaped, buf_q[:B], buf_v[:B], nthread=nthread)  # compiled
        for (j, *_), diag in zip(shaped, diags):  # off the plane: MuJoCo's own contacts, as the single run
            res["friction_utilization"][:, j], res["slip_speed"][:, j] = diag[:, 1], diag[:, 2]
            res["penetration"][:, j] = diag[:, 3]
            res["normal_force_over_weight"][:, j] = diag[:, 0] / weight[j]
        for name, arr in res.items():
            arr[buf_dead[:B]] = np.nan
            out[name][:, idx] = arr.T
        buf_i.clear()

    def fail(ids: np.ndarray, reason: str, t: float = 0.0, *, by: bool = False, law: bool = False) -> None:
        for j in ids:
            if active[j]:
                active[j] = False
                law_failed[j] = law
                diverged[j] = reason if law else f"diverged {'by' if by else 'at'} t = {t:.4f} s ({reason})"

    def law_status() -> None:
        """Compiled: robots whose law failed inside the call (its status in userdata) stop here."""
        if status is None:
            return
        for j in np.flatnonzero(active & (status[:, compiled.STATUS] != 0)):
            values = tuple(float(np.atleast_1d(v)[j]) for v in gains.values)
            why = (compiled_sensed.failure(law, values, status[j], plugin.of(s0)) if on_estimate
                   else compiled.failure(law, values, status[j]))
            fail(np.array([j]), why, law=True)
        refresh()

    ids_now: list[np.ndarray | None] = [None]  # None: every robot is still running

    def step(t: float) -> None:
        if not pending[0]:
            control()
        pending[0] = False
        if controls is not None:
            controls[:, counter[0]] = ctrl
        counter[0] += 1
        t_ref[0] += dt  # as MuJoCo advances time: a healthy robot's clock equals it exactly
        if floor_friction:
            floor_friction.apply(qpos)
        try:
            b.step(ids=ids_now[0])
        except mjbatch.SimulationError as exc:
            errors(exc, t)

    def errors(exc: mjbatch.SimulationError, t: float, *, by: bool = False) -> None:
        """Robots MuJoCo raised an error in, each with its own message."""
        for j in np.asarray(exc.ids):
            fail(np.array([j]), b.error(int(j)) or str(exc).split(": ", 1)[-1], t, by=by)
        refresh()

    def check(t_expected: float, t: float, *, warnings: bool) -> None:
        """At each sample (see :mod:`.divergence`): a reset robot's clock fell behind, a
        blown-up one is not finite; with ``warnings``, any warning counter that rose."""
        reset = active & (simtime != t_expected)
        for j in np.flatnonzero(reset):
            fail(np.array([j]), divergence.reset_reason(float(simtime[j])), t, by=True)
        bad = active & ~np.isfinite(qpos).all(axis=1)
        if bad.any():
            fail(np.flatnonzero(bad), "the state is not finite", t)
        if warnings:
            for j in np.flatnonzero(active):
                names = divergence.raised(b.get_data(int(j), scratch).warning.number)
                if names:
                    fail(np.array([j]), divergence.warning_reason(names), t, by=True)
        refresh()

    def refresh() -> None:
        ids_now[0] = None if active.all() else np.flatnonzero(active)

    def run(nstep: int, t: float) -> None:
        """nstep physics steps of every running robot, from time t."""
        if nstep <= 0:  # one physics step per sample: nothing between samples
            return
        if not use_compiled:
            for j in range(nstep):
                step(t + j * dt)
            return
        counter[0] += nstep
        for _ in range(nstep):
            t_ref[0] += dt
        with floor_friction.stepping() as inside:  # patches: set inside mj_step (sim/ground_step.py)
            if floor_friction and not inside:  # another contact filter: in Python, one step a call
                for j in range(nstep):
                    floor_friction.apply(qpos)
                    try:
                        b.step(ids=ids_now[0])
                    except mjbatch.SimulationError as exc:
                        errors(exc, t + (j + 1) * dt)
                        if not active.any():
                            break
                law_status()
                return
            try:
                b.step(ids=ids_now[0], nstep=nstep)
            except mjbatch.SimulationError as exc:
                errors(exc, t + nstep * dt, by=nstep > 1)
        law_status()

    for j, why in refused.items():  # a law that cannot answer, or keeps state: that robot, now
        fail(np.array([j]), why, law=True)
    refresh()
    counter = [0]
    t_ref = [0.0]
    next_warnings = [divergence.WARNING_EVERY]
    pending = [False]  # numpy controller: ctrl already computed for the coming step
    next_report = 1.0
    # RK4's stages overwrite the derived fields (and call the callback 4 times a step):
    # forward at each sample. Otherwise the compiled callback captures the sample's
    # acceleration inside the call that steps the whole interval (see compiled.py).
    forward_each = s0.simulation.integrator == "rk4"
    # (not for a law on the estimate: its belief is recorded after the sample's first step, which
    # holds the update at the sample's time, as the single run records it)
    capture = use_compiled and not forward_each and k > 1 and not on_estimate
    userdata = b.bind("userdata") if capture else None
    status = b.bind("userdata") if use_compiled else None  # the compiled law's status, per robot
    hook = (control_hook(callback, capture_warnings=False, wait=True)
            if use_compiled else contextlib.nullcontext())
    if estimates is not None:
        b.forward()  # the IMU's first reading: the sensors at the start (zero control), as the single run
    with hook, np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for i in range(S):
            t_i = i * k * dt
            if i:
                due = i == S - 1 or t_i + 1e-9 >= next_warnings[0]
                check(t_ref[0], t_i, warnings=due)
                if due:
                    next_warnings[0] = t_i + divergence.WARNING_EVERY
            if not active.any():
                break
            q_i, v_i = qpos.copy(), qvel.copy()
            if i == S - 1 or forward_each:
                if not use_compiled:
                    control()  # the control of the coming step, computed once (noise draws)
                    pending[0] = True
                b.forward(ids=ids_now[0])
                at_sample[0] = None  # forwarded: MuJoCo's actuator_force is the sample's
                law_status()  # the law at this sample's state (compiled): a failure stops it here
                sample(i, q_i, v_i, qacc[:, 0:3])
                if i == S - 1:
                    break
                run(k, t_i)
            elif userdata is not None:  # the compiled callback captures the acceleration
                userdata[:, 0] = 1.0
                run(k, t_i)
                if wheeled:  # and the motors' commands at the sample's state
                    at_sample[0] = userdata[:, compiled.CTRL_AT:compiled.CTRL_AT + k_w].copy()
                sample(i, q_i, v_i, userdata[:, 1:4])
            else:
                run(1, t_i)  # after it, qacc is the acceleration at the sample's state
                if wheeled:  # and ctrl the command of that step (compiled or numpy)
                    at_sample[0] = ctrl.copy()
                sample(i, q_i, v_i, qacc[:, 0:3])
                run(k - 1, t_i + dt)
            if progress is not None and t_i + k * dt >= next_report:
                progress(t_i + k * dt)
                next_report += 1.0
        flush()
    wheel_rows = ([wheels.summary(s0.sample_times, wheel_W[j], wheel_q[j], float(tau_s[j]), float(w0[j]))
                   for j in range(n)] if wheeled else [])
    return BatchResult(
        t=s0.sample_times, qpos=rec_q, qvel=rec_v, final_angular_velocity=qvel[:, 3:6].copy(),
        law_state=rec_z,
        diverged=diverged, law_failed=law_failed.tolist(), wall_time_s=time.perf_counter() - start,
        setup_s=setup_s, steps=(S - 1) * k, wheels=wheel_rows, belief=rec_b, **out,
    )
