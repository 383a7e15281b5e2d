"""sim/drive.py: which controller drives a single run, and what it starts with."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from spherebot_mj.errors import CallbackError
from spherebot_mj.sim import drive
from spherebot_mj.sim.model import compile_model, initial_state

from ..conftest import quiet

pytest.importorskip("numba")


def _at_start(s):
    model = compile_model(s)
    data = mujoco.MjData(model)
    qpos0, qvel0 = initial_state(s, model)
    data.qpos[:], data.qvel[:] = qpos0, qvel0
    return model, data, qpos0


@pytest.mark.parametrize("name, changes, compiled, estimate, stateful", [
    ("paper-a", {}, True, False, False),
    ("paper-a", {"controller.rate": 50.0}, False, False, False),  # a held controller: Python
    ("slope-los-integral-a", {}, False, False, True),  # a law with state: Python, with its memory
    ("imu-los-a", {}, True, True, False),  # on the estimate, compiled with its sensors
])
def test_the_compiled_callback_where_it_applies_else_python(name, changes, compiled, estimate, stateful):
    s = quiet(name, **changes)
    model, data, qpos0 = _at_start(s)
    d = drive.controller(s, model, data, qpos0, None)
    assert (d.compiled, d.on_estimate, d.memory is not None) == (compiled, estimate, stateful)
    assert (d.estimator is not None) == estimate
    if estimate:  # the sensors' first reading taken at the start: a forward ran
        assert np.any(data.sensordata != 0.0)


def test_asking_for_the_compiled_callback_where_it_cannot_run_is_refused():
    s = quiet("paper-a", **{"controller.rate": 50.0})
    model, data, qpos0 = _at_start(s)
    with pytest.raises(CallbackError, match="runs no controller rate or noise"):
        drive.controller(s, model, data, qpos0, True)
    assert drive.controller(s, model, data, qpos0, False).compiled is False
