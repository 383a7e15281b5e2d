"""The MuJoCo closed loop: the controller inside ``mjcb_control``, recorded on a grid.

The controller is the compiled C callback of :mod:`spherebot_mj.control.compiled` where it
applies (the paper's law, no controller rate or noise; a law on the estimate:
:mod:`spherebot_mj.control.compiled_sensed`), else a Python callback; both
give bit-identical runs. ``mjcb_control`` is process-global:
:func:`~spherebot_mj.sim.hook.control_hook` installs it for one simulation at a time,
and models are compiled before it is entered.

Stepping: ``mj_step`` runs a whole sample interval per call (``nstep``), so the
controller and the physics stay in C between samples. With the compiled controller and
nothing at a sample that needs Python (no estimator, law with state or held controller),
whole blocks of samples run in one compiled call
(:mod:`.sample_loop`: the same calls in the same order, bit for bit), and Python only words
what stopped a block.

Divergence guard: MuJoCo resets the data on a bad state (NaN or huge qpos, qvel,
qacc), which silently restarts time and clears the warning counters. After every
call the loop checks that time advanced by exactly those steps and that no warning
counter rose, and raises :class:`DivergenceError` with the time and state.

The motors' work (wheels, RK4): tallied inside the callback at every stage of every step
(:mod:`spherebot_mj.sim.work`), paused for the loop's own ``mj_forward`` calls, read at
every sample into ``extras["wheel_work"]``.

Recording (``scenario.simulation.sample_rate``): the state, and contact
diagnostics at that same state: read from the derived fields right after the
interval's first step (for euler and the implicit integrators they describe the
state before the step), or computed by ``mj_forward`` for RK4, whose stages
overwrite them. Either leaves the trajectory bit-identical.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable

import mujoco
import numpy as np

from .. import so3
from ..actuation import wheels
from ..control import compiled_sensed, sensing, words
from ..control.answer import check_start
from ..errors import DivergenceError, LawError
from ..scenario import Scenario
from . import divergence, sample_loop, sensed, shaped_diagnostics
from .diagnostics import DIAGNOSTICS as _DIAGNOSTICS
from .diagnostics import ContactProbe
from .drive import controller
from .hook import control_hook
from .model import BODY, compile_model, initial_state
from .patches import FloorFriction
from .trajectory import Trajectory
from .work import Paused, arm, work


def simulate(
    scenario: Scenario,
    *,
    progress: Callable[[float], None] | None = None,
    use_compiled: bool | None = None,
) -> Trajectory:
    """Run the MuJoCo closed loop of ``scenario`` (its ``controller.law``), recorded on its
    output grid.

    Args:
      progress: called with the simulated time (s) about once per simulated second.
      use_compiled: run the law as the compiled C callback of
        :mod:`spherebot_mj.control.compiled` (bit-identical, faster); None: whenever it
        applies (no controller rate or noise, and numba compiles the law). True with a
        rate or noise raises CallbackError.
    Returns:
      A Trajectory (model "mujoco") with extras qpos (N, 7), qvel (N, 6),
      linear_velocity (N, 3) and the contact diagnostics of
      :func:`~spherebot_mj.sim.diagnostics.contact_diagnostics`; a law with state (held, in
      Python): ``law_state`` (N, n).
    Raises:
      DivergenceError: with the time, the reason and the state; ``.partial`` holds
        the samples recorded before it.
      CallbackError: the controller raised (chained), or the hook is busy.
    """
    start = time.perf_counter()
    try:
        check_start(scenario.law, scenario)  # a law that cannot answer, or keeps state: one line, now
    except LawError as exc:
        raise LawError(f"{scenario.name}/mujoco: {exc}", partial=None) from exc.__cause__
    model = compile_model(scenario)  # before the hook: compiling fails while it is set
    data = mujoco.MjData(model)
    qpos0, qvel0 = initial_state(scenario, model)
    data.qpos[:], data.qvel[:] = qpos0, qvel0
    sim = scenario.simulation
    n, k, dt = scenario.n_samples, sim.steps_per_sample, model.opt.timestep
    rec = {
        "qpos": np.empty((n, model.nq)), "qvel": np.empty((n, model.nv)),
        "torque": np.empty((n, model.nu)),  # what the actuators deliver (body torques or motors)
    }
    rec_diag = np.empty((n, len(_DIAGNOSTICS)))  # a row a sample; rec holds its columns by name
    rec.update({name: rec_diag[:, j] for j, name in enumerate(_DIAGNOSTICS)})
    law = scenario.law
    drive = controller(scenario, model, data, qpos0, use_compiled)
    callback, use_compiled, estimator, memory, clock = (drive.callback, drive.compiled, drive.estimator,
                                                        drive.memory, drive.clock)
    if memory is not None:
        rec["law_state"] = np.empty((n, len(law.state_names)))
    if drive.on_estimate:
        rec["belief"] = np.empty((n, sensed.BELIEF))
    per_step = sensing.held(scenario) and not use_compiled  # the held callback reads the clock
    body = model.body(BODY).id
    rk4 = model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4  # its stages overwrite derived fields

    status = words.STATUS
    userdata, warnings = data.userdata, data.warning.number  # live views, read after every call
    floor_friction = FloorFriction([model], [scenario])
    # the motors' work at the physics rate (sim/work.py): RK4's update is the tally's exactly; the
    # other integrators treat the bearings' damping (euler) or the back-EMF (implicit) implicitly
    tally = arm(model, data, scenario) if scenario.wheels is not None and rk4 else None
    if tally is not None:
        rec["work"] = np.empty(n)

    patched, step = bool(floor_friction), mujoco.mj_step

    def advance(nstep: int) -> bool:
        """nstep physics steps; False on a divergence: a reset (time off) or any warning.
        A law that failed (compiled: its status in userdata; Python: LawError) stops the run."""
        t_next = data.time
        for _ in range(nstep):
            t_next += dt  # as MuJoCo advances time
        if not (per_step or patched):
            step(model, data, nstep=nstep)
        elif per_step:
            for _ in range(nstep):
                floor_friction.apply(data.qpos)  # the friction under the ball (patches only)
                step(model, data)
                clock.step += 1
        else:
            with floor_friction.stepping() as inside:  # set inside mj_step (sim/ground_step.py)
                if inside:
                    step(model, data, nstep=nstep)
                else:  # another contact filter is installed: set in Python, one step a call
                    for _ in range(nstep):
                        floor_friction.apply(data.qpos)
                        step(model, data)
        law_answered()
        return data.time == t_next and not any(warnings.tolist())

    def law_answered() -> None:
        """The compiled law's status, after every call that ran it (steps and forwards)."""
        if use_compiled and userdata[status]:
            values, u = scenario.law_values, userdata
            raise LawError(compiled_sensed.failure(law, values, u, estimator.code) if estimator is not None
                           else words.failure(law, values, u))

    def forward() -> None:
        """mj_forward at the state in data: a look, not a step, so the motors' work is not tallied."""
        with Paused(data, tally):
            mujoco.mj_forward(model, data)

    # the contact diagnostics compiled, into rec_diag's row (sim/shaped_diagnostics.py); else in Python
    fast = shaped_diagnostics.probe(model, data, rec_diag, body=body)
    probe = ContactProbe(model, data, body=body) if fast is None else None
    rec_qpos, rec_qvel, rec_torque = rec["qpos"], rec["qvel"], rec["torque"]
    qpos_now, qvel_now, force_now = data.qpos, data.qvel, data.actuator_force  # live views

    def record(i: int, qvel: np.ndarray) -> None:
        rec_qvel[i] = qvel
        rec_torque[i] = force_now
        if probe is None:
            fast(qvel, i)
        else:
            rec_diag[i] = probe(qvel)
        if estimator is not None:
            rec["belief"][i] = sensed.belief_row(estimator)
        if memory is not None:  # the state the torque in force was computed with
            rec["law_state"][i] = memory.used

    def kept(i: int, qvel: np.ndarray, t_i: float, reason: str) -> None:
        """Sample ``i``'s first step diverged: forward its state again to record it, then stop."""
        data.qpos[:], data.qvel[:], data.time = rec_qpos[i], qvel, t_i
        forward()
        law_answered()
        record(i, qvel)
        _diverged(scenario, reason, t_i, 1, rec, i + 1)

    def stopped(exc: LawError, filled: int) -> LawError:
        """The run ends where the law failed; the ``filled`` samples before are kept."""
        return LawError(f"{scenario.name}/mujoco: {exc}", partial=_trajectory(scenario, rec, filled, {}))

    next_report = 1.0

    def report() -> None:
        """Progress about once a simulated second (outside the law's try: the caller's own
        errors are theirs)."""
        nonlocal next_report
        if progress is not None and data.time >= next_report:
            progress(float(data.time))
            next_report = float(np.floor(data.time)) + 1.0

    # whole blocks of samples in one compiled call where no sample needs Python (sim/sample_loop.py)
    run_blocks = (sample_loop.prepare(model, data, rec, rec_diag, body=body, k=k, status=status, tally=tally)
                  if use_compiled and fast is not None and estimator is None and memory is None
                  and not per_step else None)
    # a block is at most a simulated second (Ctrl-C is seen between blocks), and ends where the
    # Python loop would report progress
    per_block = max(1, int(round(sim.sample_rate)))

    filled = 0
    setup_s = time.perf_counter() - start
    with control_hook(callback) as messages:
        done = 0  # the samples the compiled loop recorded
        while run_blocks is not None and done < n - 1:  # the last sample below, in Python
            # patches: the friction under the ball set inside mj_step (and RK4's forward) by the
            # compiled contact filter, released for the block and held after, as for advance
            with floor_friction.stepping() if patched else contextlib.nullcontext(True) as inside:
                if not inside:  # another contact filter is installed: the Python loop from here
                    break
                j, code, t_i = run_blocks(done, min(n - 1, done + per_block),
                                          next_report if progress is not None else math.inf)
            filled = j + 1 if code in (sample_loop.LAW_AFTER, sample_loop.DIVERGED_REST) else j
            try:
                if code in (sample_loop.LAW_BEFORE, sample_loop.LAW_AFTER):
                    law_answered()  # raises, with the law's words
                elif code == sample_loop.DIVERGED_FIRST:
                    kept(j, rec_qvel[j].copy(), t_i, _reason(data, messages))
                elif code == sample_loop.DIVERGED_REST:  # RK4: all k steps; else the k - 1 after the first
                    t_from, steps = (t_i, k) if rk4 else (t_i + dt, k - 1)
                    _diverged(scenario, _reason(data, messages), t_from, steps, rec, filled)
            except LawError as exc:
                raise stopped(exc, filled) from exc.__cause__
            done = j
            report()
        for i in range(done, n):
            rec_qpos[i] = qpos_now
            if tally is not None:
                rec["work"][i] = work(data, tally)  # at this sample's state, before its steps
            qvel, t_i = qvel_now.copy(), data.time
            try:
                if i == n - 1 or rk4:
                    if patched:
                        floor_friction.apply(data.qpos)
                    forward()
                    law_answered()  # the law at this sample's state, before it is recorded
                    record(i, qvel)
                    filled = i + 1
                    if i == n - 1:
                        break
                    if not advance(k):
                        _diverged(scenario, _reason(data, messages), t_i, k, rec, filled)
                else:
                    # after one step of these integrators the derived fields (contacts, forces,
                    # actuator_force) are those of the sample's state: no extra mj_forward
                    if not advance(1):  # keep the sample
                        kept(i, qvel, t_i, _reason(data, messages))
                    record(i, qvel)
                    filled = i + 1
                    if k > 1 and not advance(k - 1):
                        _diverged(scenario, _reason(data, messages), t_i + dt, k - 1, rec, filled)
            except LawError as exc:
                raise stopped(exc, filled) from exc.__cause__
            report()
    info = {"wall_time_s": time.perf_counter() - start, "setup_wall_time_s": setup_s,
            "rest_height": float(qpos0[2]),
            "compiled_controller": bool(use_compiled),
            "controller": {"law": law.name, "path": "compiled" if use_compiled else "python",
                           "params": scenario.controller.law_params}}
    return _trajectory(scenario, rec, filled, info)


def _reason(data: mujoco.MjData, messages: list[str]) -> str:
    names = divergence.raised(data.warning.number)
    if messages:
        return "MuJoCo: " + messages[-1].rstrip(".")
    if names:
        return divergence.warning_reason(names)
    return divergence.reset_reason(data.time)


def _diverged(scenario: Scenario, reason: str, t: float, nstep: int, rec: dict, filled: int) -> None:
    within = f" (within {nstep} steps)" if nstep > 1 else ""
    state = "qpos = [" + ", ".join(f"{v:.4g}" for v in rec["qpos"][filled - 1]) + "]"
    partial = _trajectory(scenario, rec, filled, {"diverged_at": t})
    raise DivergenceError(
        f"{scenario.name}/mujoco (law '{scenario.controller.law}') diverged at t = {t:.4f} s{within} "
        f"({reason}); last recorded {state}; "
        f"try a smaller simulation.timestep (now {scenario.simulation.timestep:g} s), lower gains "
        "or a softer contact",
        partial=partial,
    )


def _trajectory(scenario: Scenario, rec: dict, n: int, info: dict) -> Trajectory:
    qpos, qvel = rec["qpos"][:n], rec["qvel"][:n]
    extras = {name: np.ascontiguousarray(rec[name][:n]) for name in _DIAGNOSTICS}
    extras.update(qpos=qpos, qvel=qvel, linear_velocity=qvel[:, 0:3])
    if "belief" in rec:
        extras.update(sensed.extras(rec["belief"][:n]))
    if "law_state" in rec:  # a law with state: (N, n), as of the controller's last update
        extras["law_state"] = rec["law_state"][:n].copy()
    delivered = rec["torque"][:n].copy()
    torque = delivered
    if scenario.wheels is not None:  # the motors' torques, and what they give the shell
        W = qvel[:, 6:]
        extras.update(wheel_speed=W.copy(), motor_torque=delivered)
        if "work" in rec:  # J, at each sample: the power reaching the rotors, at the physics rate
            extras["wheel_work"] = rec["work"][:n].copy()
        torque = wheels.equivalent_torque(qvel[:, 3:6], W, delivered, scenario)
    return Trajectory(
        t=scenario.sample_times[:n], position=qpos[:, 0:3].copy(),
        rotation=so3.quat_to_matrix(qpos[:, 3:7]) if n else np.empty((0, 3, 3)),
        angular_velocity=qvel[:, 3:6].copy(), torque=torque,
        model="mujoco", scenario=scenario, extras=extras, info=info,
    )
