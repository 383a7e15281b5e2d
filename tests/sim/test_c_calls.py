"""sim/c_calls.py: MuJoCo's C functions found in its library, and called from compiled code."""

from __future__ import annotations

import ctypes

import mujoco
import numpy as np
import pytest

from spherebot_mj.sim import c_calls

from ..conftest import quiet


def test_the_addresses_are_the_functions_they_name():
    """mj_forward and mj_step at distinct addresses; libm's pow, called through its address,
    is Python's float power bit for bit (the compiled diagnostics' x ** y)."""
    forward, step = c_calls.addresses("mj_forward", "mj_step")
    assert forward and step and forward != step
    pow_ = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_double, ctypes.c_double)(c_calls.pow_address())
    for x, y in ((2.0, 0.5), (0.3, 1.7), (1e-3, 2.0)):
        assert pow_(x, y) == x ** y


def test_a_compiled_call_of_mj_forward_is_mujocos():
    """mj_forward called from numba through its address leaves the data exactly as
    ``mujoco.mj_forward`` does (accelerations, contacts' forces)."""
    numba = pytest.importorskip("numba")
    from spherebot_mj.sim.model import compile_model

    call = c_calls.model_data_call()

    @numba.njit
    def forward(fn, m, d):
        call(fn, m, d)

    model = compile_model(quiet("paper-a"))
    a, b = mujoco.MjData(model), mujoco.MjData(model)
    for d in (a, b):
        d.qvel[:] = [0.1, -0.2, 0.0, 0.5, -0.3, 1.0]
        d.ctrl[:] = [0.2, 0.1, -0.3]
    mujoco.mj_forward(model, a)
    fn = np.uint64(c_calls.addresses("mj_forward")[0])
    forward(fn, np.uint64(model._address), np.uint64(b._address))
    assert np.array_equal(a.qacc, b.qacc) and np.array_equal(a.efc_force, b.efc_force)
    assert b.ncon == a.ncon >= 1
