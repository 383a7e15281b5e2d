"""The single run's Python callback: a law's answer checked in the words of every path, and a
held controller computing a new torque only at the first call of every hold-th step."""

import math

import mujoco
import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.control import sensing
from spherebot_mj.control.gains import Gains
from spherebot_mj.errors import LawError
from spherebot_mj.sim.callback import Clock, checked, make_callback
from spherebot_mj.sim.model import compile_model, initial_state

R = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)


def test_a_law_that_raises_or_answers_nan_is_a_law_error_naming_it():
    def raising(x, y, R, w, values, h):
        raise ValueError("no answer here")

    with pytest.raises(LawError, match=r"law 'mine' raised ValueError: no answer here at t = 0.5") as err:
        checked(raising, "mine")(0.5, 1.0, 2.0, R, (0.0, 0.0, 0.0), (), (0.0, 0.0, 0.0))
    assert isinstance(err.value.__cause__, ValueError)
    with pytest.raises(LawError, match=r"returned \(nan, 0.0, 0.0\), not three finite torques"):
        checked(lambda *a: (math.nan, 0.0, 0.0), "mine")(0.5, 1.0, 2.0, R, (0.0, 0.0, 0.0), (), None)
    fine = checked(lambda *a: (1.0, 2.0, 3.0), "mine")
    assert fine(0.0, 0.0, 0.0, R, (0.0, 0.0, 0.0), (), None) == (1.0, 2.0, 3.0)


def test_a_held_controller_updates_every_hold_th_step_and_holds_between():
    s = scenario.load("paper-a").replace(**{"controller.rate": 100.0})  # 1 ms steps: a new torque every 10th
    hold = sensing.hold_steps(s)
    assert hold == 10
    model = compile_model(s)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = initial_state(s, model)
    clock = Clock()
    callback = make_callback(Gains.from_scenario(s), scenario=s, clock=clock)
    seen = []
    for step in range(35):
        clock.step = step
        callback(model, data)
        seen.append(data.ctrl.copy())
        data.qvel[3:6] += 0.01  # the state moves on: a continuous law would answer anew each call
        callback(model, data)  # a later call in the same step (RK4's stages) holds, too
        assert np.array_equal(data.ctrl, seen[-1])
    changed = [k for k in range(1, 35) if not np.array_equal(seen[k], seen[k - 1])]
    assert changed == [10, 20, 30]
