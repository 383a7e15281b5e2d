"""The compiled mjcb_control against the Python callback and the controller itself."""

import mujoco
import numpy as np
import pytest

from spherebot_mj import scenario, so3
from spherebot_mj.control import compiled
from spherebot_mj.control.gains import Gains
from spherebot_mj.control.paper import torque_components
from spherebot_mj.errors import CallbackError, SpherebotWarning
from spherebot_mj.sim import closed_loop, model

from ..conftest import quiet

_DIAG = ("torque", "normal_force", "friction_utilization", "slip_speed", "penetration")


def mismatched():
    """Gains and beliefs away from the plant's, so every number of the numeric field matters."""
    return quiet("paper-b", **{"controller.kp": 3.0, "controller.kv": 7.0, "controller.radius": 0.22,
                               "controller.inertia": [0.11, 0.13, 0.17], "simulation.duration": 1.5})


def test_the_callback_computes_the_controller_bit_for_bit_on_random_states():
    s = mismatched()
    m = model.compile_model(s)
    d = mujoco.MjData(m)
    compiled.check(m, d)
    gains = Gains.from_scenario(s)
    rng = np.random.default_rng(1)
    with closed_loop.control_hook(compiled.callback()):
        for _ in range(50):
            q = rng.normal(size=4)
            d.qpos[:] = [*rng.uniform(-3, 3, 2), 0.2, *q]  # not unit: R is that of q / |q|
            d.qvel[:] = rng.normal(size=6)
            mujoco.mj_forward(m, d)
            x, y, _, qw, qx, qy, qz = d.qpos.tolist()
            w = tuple(d.qvel.tolist()[3:6])
            expect = torque_components(x, y, so3.quat_entries(qw, qx, qy, qz), w, gains)
            assert d.ctrl.tolist() == list(expect)


@pytest.mark.parametrize("integrator", ["implicitfast", "euler", "implicit", "rk4"])
def test_compiled_and_python_callbacks_give_the_same_run(integrator):
    """Both run inside mj_step at every call MuJoCo makes (RK4: 4 a step): bit-identical."""
    s = mismatched().replace(**{"simulation.integrator": integrator})
    a = closed_loop.simulate(s, use_compiled=True)
    b = closed_loop.simulate(s, use_compiled=False)
    assert a.info["compiled_controller"] and not b.info["compiled_controller"]
    assert np.array_equal(a.extras["qpos"], b.extras["qpos"])
    assert np.array_equal(a.extras["qvel"], b.extras["qvel"])
    for key in _DIAG:
        assert np.array_equal(a.extras.get(key, a.torque), b.extras.get(key, b.torque), equal_nan=True)


def test_capture_gives_the_acceleration_at_the_flagged_state():
    """One controller call a step (not RK4, whose samples the engine forwards instead)."""
    s = scenario.load("paper-a").replace(**{"simulation.integrator": "implicitfast"})
    m = model.compile_model(s)
    d, e = mujoco.MjData(m), mujoco.MjData(m)
    for data in (d, e):
        data.qpos[:], data.qvel[:] = model.initial_state(s, m)
    with closed_loop.control_hook(compiled.callback()):
        mujoco.mj_step(m, d, nstep=7)
        mujoco.mj_step(m, e, nstep=7)
        d.userdata[0] = 1.0
        mujoco.mj_step(m, d, nstep=5)  # captures during its second step
        mujoco.mj_step(m, e)  # the reference: qacc of the step from the same state
        expect = e.qacc[0:3].copy()
        mujoco.mj_step(m, e, nstep=4)
    assert d.userdata[0] == 0.0 and d.userdata[1:4].tolist() == expect.tolist()
    assert np.array_equal(d.qpos, e.qpos)  # capturing changes nothing


def test_foreign_models_are_refused():
    m = mujoco.MjModel.from_xml_string("<mujoco><worldbody><body><freejoint/><geom size='.1'/>"
                                       "</body></worldbody></mujoco>")
    with pytest.raises(CallbackError, match="spherebot model"):
        compiled.check(m)


def test_held_controllers_and_custom_laws_stay_on_the_python_path():
    s = scenario.load("paper-a")
    assert compiled.eligible(s)
    assert not compiled.eligible(s.replace(**{"controller.rate": 50.0}))
    assert not compiled.eligible(s.replace(**{"controller.noise_position": 0.01}))
    assert not compiled.eligible(s, law=lambda *a: (0.0, 0.0, 0.0))


def test_a_layout_it_cannot_read_falls_back_to_python_with_a_warning(monkeypatch):
    # implicitfast: the numpy engine is bit-identical there too (one controller call a step)
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.5,
                                            "simulation.integrator": "implicitfast"})
    fast = closed_loop.simulate(s)
    assert fast.info["compiled_controller"]

    def refuse(*_a, **_k):
        raise CallbackError("this MuJoCo's struct layout is not what the compiled controller reads")

    monkeypatch.setattr(compiled, "check", refuse)
    monkeypatch.setattr(compiled, "_WARNED", [])
    with pytest.warns(SpherebotWarning, match="Python controller instead"):
        slow = closed_loop.simulate(s)
    assert not slow.info["compiled_controller"]
    assert np.array_equal(fast.extras["qpos"], slow.extras["qpos"])
    from spherebot_mj.sim import engine

    res = engine.simulate_batch([s], record=True)  # the engine falls back to numpy too
    assert np.array_equal(res.qpos[0], fast.extras["qpos"])
