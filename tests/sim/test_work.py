"""The motors' work tallied at the physics rate (spherebot_mj.sim.work): the same on the compiled
and Python callbacks, left out of the loop's own forwards, kept only where it is exact (RK4)."""

import warnings

import mujoco
import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.actuation import wheels
from spherebot_mj.checks import wheels as wheel_checks
from spherebot_mj.errors import SpherebotWarning
from spherebot_mj.sim import closed_loop, engine, work
from spherebot_mj.sim.model import compile_model

from .. import laws


def jittery(**changes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        return scenario.load("wheels-los-a").replace(**{
            "controller.law": laws.spec("jitter"), "controller.amp": 0.3, "controller.bias": 0.05,
            "wheels.friction": 0.0003, "simulation.duration": 2.0, **changes})


def test_rk4_weights_are_its_stages():
    assert sum(work.RK4_WEIGHTS) == pytest.approx(1.0)
    assert work.RK4_WEIGHTS[1] == work.RK4_WEIGHTS[2] == 2 * work.RK4_WEIGHTS[0] == 2 * work.RK4_WEIGHTS[3]


def test_the_compiled_and_python_callbacks_tally_the_same_work_and_leave_the_physics_alone():
    """Bit for bit the same tally on both paths, and the same trajectory as the batched engine,
    which keeps none; the work is the kinetic energy's change within 1e-5 J (measured 1e-7)."""
    s = jittery()
    a, b = closed_loop.simulate(s), closed_loop.simulate(s, use_compiled=False)
    assert a.info["controller"]["path"] == "compiled" and b.info["controller"]["path"] == "python"
    assert np.array_equal(a.extras["wheel_work"], b.extras["wheel_work"])
    assert np.array_equal(a.extras["qpos"], engine.simulate_batch([s], record=True).qpos[0])
    assert a.extras["wheel_work"][0] == 0.0 and abs(a.extras["wheel_work"][-1]) > 0.1
    T = wheels.kinetic_energy(a.angular_velocity, a.wheel_speed, a.extras["linear_velocity"], s, s.robot.mass)
    assert np.abs(T - T[0] - a.extras["wheel_work"]).max() < 1e-5


def test_the_loop_s_own_forwards_are_not_steps():
    """A forward inside ``Paused`` leaves the tally as it was; outside, each controller call
    counts (here the Python tally, one RK4 stage of weight h/6)."""
    s = jittery()
    model = compile_model(s)
    data = mujoco.MjData(model)
    data.qvel[6:9] = [10.0, -5.0, 3.0]
    o = work.arm(model, data, s)
    add = work.tally(s)
    data.ctrl[:] = [0.5, 0.5, 0.5]
    before = data.userdata.copy()
    with work.Paused(data, o):
        add(data)  # as a callback inside mj_forward would
    assert np.array_equal(data.userdata, before)
    add(data)
    assert data.userdata[o] == 2.0  # one call tallied
    # the open step's impulse: the motor's torque less the bearing's, weight h / 6
    q = [wheels.motors(s)[0] * 0.5 - wheels.motors(s)[0] / 600.0 * w for w in (10.0, -5.0, 3.0)]
    h = model.opt.timestep
    np.testing.assert_allclose(data.userdata[o + 10:o + 13],
                               [h / 6 * (qi - 0.0003 * w) for qi, w in zip(q, (10.0, -5.0, 3.0))])
    # closed at the speeds now: the impulse on the mean of the start's and today's (the same) speeds
    assert work.work(data, o) == pytest.approx(sum(h / 6 * (qi - 0.0003 * w) * w
                                                   for qi, w in zip(q, (10.0, -5.0, 3.0))))


def test_other_integrators_keep_no_tally_and_the_check_says_so():
    """euler (the bearings' damping implicit) and implicit (the back-EMF too) are not the tally's
    update: no tally, and the energy check falls back to the sample grid's quadrature."""
    tr = closed_loop.simulate(jittery(**{"simulation.integrator": "implicit"}))
    assert "wheel_work" not in tr.extras
    assert "quadrature" in wheel_checks.assess(tr)["checks"]["energy"]["detail"]
