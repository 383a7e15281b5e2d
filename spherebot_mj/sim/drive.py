"""What drives a single MuJoCo run (:mod:`.closed_loop`): the compiled ``mjcb_control``
where it applies and reads the model and data right (a law on the truth,
:mod:`spherebot_mj.control.compiled`; on the estimate, :mod:`spherebot_mj.control.compiled_sensed`),
else the Python callback (:mod:`.callback`; on the estimate, :mod:`.sensed`), with the memory
of a law with state and the clock a held controller reads."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from .. import actuation
from ..control import compiled, compiled_sensed, sensing, words
from ..control.gains import Gains
from ..control.state import Memory
from ..errors import CallbackError
from ..scenario import Scenario
from . import sensed
from .callback import Clock, checked, make_callback
from .work import tally as work_tally


@dataclass(frozen=True)
class Drive:
    """What drives a run: the ``mjcb_control`` callback, whether it is the compiled one, the
    estimator of a law on the estimate (None on the truth), the memory of a law with state
    (None for a pure law) and the clock a held controller reads."""

    callback: Any
    compiled: bool
    on_estimate: bool
    estimator: Any
    memory: Memory | None
    clock: Clock


def controller(scenario: Scenario, model: mujoco.MjModel, data: mujoco.MjData, qpos0: np.ndarray,
           use_compiled: bool | None) -> Drive:
    """The controller of a single run (:func:`.closed_loop.simulate`'s ``use_compiled``): the
    compiled callback
    where it applies and reads this model and data right, else the Python one; a law on the
    estimate has its sensors' first reading taken here (one ``mj_forward`` at the start)."""
    clock = Clock()
    law = scenario.law
    act = actuation.of(scenario)
    plan = act.plan(scenario)
    on_estimate = sensing.estimated(scenario)
    if use_compiled is None:  # checks model and data
        use_compiled = (compiled_sensed.usable if on_estimate else compiled.usable)(scenario, model, data)
    elif use_compiled and on_estimate:
        if not compiled_sensed.eligible(scenario):
            raise CallbackError("use_compiled=True: the compiled callback on the estimate drives body "
                                "torques only; pass use_compiled=None or False")
        compiled_sensed.check(model, data, nvalues=len(law.params))
    elif use_compiled:
        if sensing.held(scenario):
            raise CallbackError("use_compiled=True: the compiled callback runs no controller rate or "
                                "noise (nor a law with state); pass use_compiled=None or False")
        words.check(model, data, nvalues=len(law.params), plan=plan, ndata=len(act.data(scenario)))
    estimator = None
    # a law with state: its state, one forward-Euler update per controller update (control/state.py)
    dt = model.opt.timestep
    memory = Memory(law, dt=sensing.hold_steps(scenario) * dt) if law.stateful else None
    if use_compiled and on_estimate:  # the law on the belief, compiled: the run's sensing in userdata
        estimator = sensed.estimator_of(scenario, qpos0)
        callback: Any = compiled_sensed.callback(law, estimator.code)
        sensed.attach(estimator, model, data.userdata)
        mujoco.mj_forward(model, data)  # the IMU's first reading: the sensors at the start
    elif use_compiled:
        callback = compiled.callback(law, plan)
    elif on_estimate:  # the law reads the estimator's belief
        callback = sensed.make_callback(scenario, checked(memory or law, law.name), scenario.law_values,
                                        clock, model, qpos0)
        estimator = callback.estimator
        if scenario.wheels is not None:  # the motors' work, stage by stage, as make_callback's
            on_belief, add = callback, work_tally(scenario)

            def callback(m: mujoco.MjModel, d: mujoco.MjData) -> None:
                on_belief(m, d)
                add(d)

        mujoco.mj_forward(model, data)  # the IMU's first reading: the sensors at the start
    else:
        callback = make_callback(Gains.from_scenario(scenario), scenario=scenario, clock=clock, memory=memory)
    return Drive(callback, bool(use_compiled), on_estimate, estimator, memory, clock)


__all__ = ["Drive", "controller"]
