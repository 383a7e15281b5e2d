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
  seconds; see tests/sim/test_engine.py). With a controller rate or noise
  (:mod:`spherebot_mj.control.sensing`) both paths hold the control over each update, and
  agree bit for bit for every integrator. So does a law with state (:mod:`spherebot_mj.control.state`):
  held, each robot's state its own array entry, advanced once an update.
* estimated (``[sensing] state = "estimated"``): each robot's own estimator and the single run's
  callback, in Python between steps (:mod:`spherebot_mj.sim.sensed_batch`), bit for bit with
  the single run for every integrator.

How the batch runs, in the parts of a stepping object (:class:`BatchStepper`), as MuJoCo's
``rollout`` and dm_control's environment hooks split theirs: the checks and the set-up
(:func:`_prepare`: one kind of batch, the laws' start, the compiled callback where it
applies), then a controller (:mod:`.batch_control`, the numpy path; none compiled), a
recorder (:mod:`.batch_record`: the samples and their metrics, :mod:`.batch_metrics`), the
robots' health (:mod:`.batch_health`: who stopped, and why) and the stepper's own
:meth:`~BatchStepper.step` and :meth:`~BatchStepper.run`, driven by the sample loop
(:meth:`~BatchStepper.samples`). The contract, :class:`~.batch.BatchResult` and
:func:`~.batch.structure_key`, is :mod:`.batch`'s, shared with :mod:`.mjx_engine`.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import mujoco
import numpy as np

from .. import actuation
from ..control import compiled, compiled_sensed, sensing, words
from ..control.answer import check_start
from ..errors import LawError
from ..scenario import Scenario
from ..sensing import plugin
from . import contact_sensor
from .batch import BatchEngine, BatchResult, structure_key
from .batch_metrics import sample_metrics
from .batch_stepper import BatchSetup, BatchStepper
from .model import compile_model, initial_state
from .sensed_batch import SensedBatch

__all__ = ["BatchResult", "BatchStepper", "sample_metrics", "simulate_batch", "structure_key"]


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
    setup = _prepare(scenarios, controls=controls, use_compiled=use_compiled)
    setup_s = time.perf_counter() - start
    stepper = BatchStepper(scenarios, setup, nthread=nthread, record=record, controls=controls)
    stepper.samples(progress)
    return stepper.result(wall_time_s=time.perf_counter() - start, setup_s=setup_s)


_engine: BatchEngine = simulate_batch  # the batch contract, checked by mypy


def _prepare(scenarios: list[Scenario], *, controls: np.ndarray | None,
             use_compiled: bool | None) -> BatchSetup:
    """The checks and the set-up of a batch: one structure key, the laws' start, the models,
    and the compiled callback where it applies (compiled once per law and process, about 0.6 s,
    or loaded from the disk cache)."""
    keys = {structure_key(s) for s in scenarios}
    if len(keys) != 1:
        raise ValueError("scenarios of one batch must share timestep, integrator, duration, "
                         f"sample rate, condim, cone, controller rate/noise and law; got {len(keys)} kinds")
    s0 = scenarios[0]
    # the law on the belief: compiled_sensed's callback where it applies, else each robot's Python
    # estimator between steps (sim/sensed_batch.py); both bit for bit with the single run
    on_estimate = sensing.estimated(s0)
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
    # off the plane, the contact diagnostics as a sensor filled inside the steps (sim/contact_sensor.py)
    models = [contact_sensor.compile_model(s) if s.ground.shapes else compile_model(s) for s in scenarios]
    scratch = mujoco.MjData(models[0])  # each robot's data is copied here to read its warnings
    first = 0
    if use_compiled is None:
        use_compiled = (controls is None and len(refused) < len(scenarios)
                        and fitting.usable(s0, models[0], scratch))
        first = 1  # usable() checked the first model, and the data layout
    act = actuation.of(s0)
    plan = act.plan(s0)  # the same for every robot of a batch (structure_key)
    if use_compiled and on_estimate:
        for m in models[first:]:
            compiled_sensed.check(m, scratch if first == 0 else None, nvalues=len(law.params))
    elif use_compiled:
        for s, m in zip(scenarios[first:], models[first:]):
            words.check(m, scratch if first == 0 else None, nvalues=len(law.params), plan=plan,
                           ndata=len(act.data(s)))
    states = [initial_state(s, m) for s, m in zip(scenarios, models)]
    # robots whose law reads the estimate, not compiled: one estimator each, on the Python path
    estimates = (SensedBatch(scenarios, models, np.array([q for q, _ in states]))
                 if on_estimate and not use_compiled else None)
    callback = None
    if use_compiled:
        callback = (compiled_sensed.callback(law, plugin.of(s0)) if on_estimate
                    else compiled.callback(law, plan))
    return BatchSetup(models=models, states=states, scratch=scratch, refused=refused, callback=callback,
                  estimates=estimates)
