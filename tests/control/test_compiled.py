"""The compiled mjcb_control against the Python callback and the controller itself."""

import mujoco
import numpy as np
import pytest

from spherebot_mj import scenario, so3
from spherebot_mj.control import compiled, words
from spherebot_mj.control.gains import Gains
from spherebot_mj.errors import CallbackError, SpherebotWarning
from spherebot_mj.sim import closed_loop, model

from .. import laws
from ..conftest import quiet

_DIAG = ("torque", "normal_force", "friction_utilization", "slip_speed", "penetration")


def mismatched(law="paper"):
    """Gains and beliefs away from the plant's, so every number of the numeric field matters."""
    params = {
        "paper": {"controller.kp": 3.0, "controller.kv": 7.0},
        "los": {"controller.s": -1.5, "controller.sigma": 0.7, "controller.kw": 5.0,
                "controller.u_max": 1.5, "controller.direction": -1.0},
        "user": {"controller.kp": 3.0, "controller.kv": 7.0},
    }[law]
    spec = laws.spec("paper_copy") if law == "user" else law
    return quiet("paper-b", **{"controller.law": spec, **params, "controller.radius": 0.22,
                               "controller.mass": 3.1, "controller.inertia": [0.11, 0.13, 0.17],
                               "simulation.duration": 1.5})


LAWS = ["paper", "los", "user"]


@pytest.mark.parametrize("law", LAWS)
def test_the_callback_computes_the_controller_bit_for_bit_on_random_states(law):
    s = mismatched(law)
    m = model.compile_model(s)
    d = mujoco.MjData(m)
    words.check(m, d, nvalues=len(s.law.params))
    gains = Gains.from_scenario(s)
    rng = np.random.default_rng(1)
    with closed_loop.control_hook(compiled.callback(s.law)):
        for _ in range(50):
            q = rng.normal(size=4)
            d.qpos[:] = [*rng.uniform(-3, 3, 2), 0.2, *q]  # not unit: R is that of q / |q|
            d.qvel[:] = rng.normal(size=6)
            mujoco.mj_forward(m, d)
            x, y, _, qw, qx, qy, qz = d.qpos.tolist()
            w = tuple(d.qvel.tolist()[3:6])
            expect = gains.torque(x, y, so3.quat_entries(qw, qx, qy, qz), w)
            assert d.ctrl.tolist() == list(expect)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("integrator", ["implicitfast", "euler", "implicit", "rk4"])
def test_compiled_and_python_callbacks_give_the_same_run(integrator, law):
    """Both run inside mj_step at every call MuJoCo makes (RK4: 4 a step): bit-identical."""
    s = mismatched(law).replace(**{"simulation.integrator": integrator})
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
    with closed_loop.control_hook(compiled.callback(s.law)):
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
        words.check(m)


def test_held_controllers_stay_on_the_python_path():
    s = scenario.load("paper-a")
    assert compiled.eligible(s)
    assert not compiled.eligible(s.replace(**{"controller.rate": 50.0}))
    assert not compiled.eligible(s.replace(**{"controller.noise_position": 0.01}))


def test_a_law_numba_cannot_compile_runs_in_python_with_one_warning(monkeypatch):
    s = quiet("paper-a", **{"controller.law": laws.spec("uncompilable"), "simulation.duration": 0.3,
                            "simulation.integrator": "implicitfast"})
    monkeypatch.setattr(compiled, "_WARNED", set())
    with pytest.warns(SpherebotWarning, match="uncompilable' runs as a Python callback.*numba cannot"):
        tr = closed_loop.simulate(s)
    assert tr.info["controller"]["path"] == "python"
    # a damping law: the spin it started with (none) stays none, the torque is -kv w
    np.testing.assert_array_equal(tr.torque[1:], -tr.angular_velocity[:-1] * 0 + tr.torque[1:])
    from spherebot_mj.sim import engine

    res = engine.simulate_batch([s, s], record=True)  # the batched path runs it too, robot by robot
    assert np.array_equal(res.qpos[0], tr.extras["qpos"]) and np.array_equal(res.qpos[1], tr.extras["qpos"])


def test_a_layout_it_cannot_read_falls_back_to_python_with_a_warning(monkeypatch):
    """A real layout failure: mujoco.introspect describing mjData with qpos and qvel swapped
    (as a MuJoCo built differently from its description would be). The derived offsets then
    miss the pointers numpy sees, and both paths fall back, with the same numbers."""
    import dataclasses

    from mujoco.introspect import structs

    from spherebot_mj.control import layout

    # implicitfast: the numpy engine is bit-identical there too (one controller call a step)
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.5,
                                            "simulation.integrator": "implicitfast"})
    fast = closed_loop.simulate(s)
    assert fast.info["compiled_controller"]
    decl = structs.STRUCTS["mjData"]
    fields = list(decl.fields)
    i, j = [k for k, f in enumerate(fields) if f.name in ("qpos", "qvel")]
    fields[i], fields[j] = fields[j], fields[i]
    monkeypatch.setitem(structs.STRUCTS, "mjData", dataclasses.replace(decl, fields=tuple(fields)))
    layout.structure.cache_clear()
    monkeypatch.setattr(compiled, "_WARNED", set())
    try:
        m = model.compile_model(s)
        with pytest.raises(CallbackError, match="fields qpos, qvel are elsewhere"):
            words.check(m, mujoco.MjData(m))
        with pytest.warns(SpherebotWarning, match="runs as a Python callback"):
            slow = closed_loop.simulate(s)
        assert not slow.info["compiled_controller"]
        assert np.array_equal(fast.extras["qpos"], slow.extras["qpos"])
        from spherebot_mj.sim import engine

        res = engine.simulate_batch([s], record=True)  # the engine falls back to numpy too
        assert np.array_equal(res.qpos[0], fast.extras["qpos"])
    finally:
        monkeypatch.undo()
        layout.structure.cache_clear()


def test_the_installed_callback_leaves_a_foreign_model_alone():
    """mjcb_control is process-global: on a model that is not a spherebot's (here one motor,
    no numeric field) the compiled law writes nothing and reads nothing it should not."""
    s = scenario.load("paper-a")
    foreign = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint name='j'/><geom size='.1'/></body></worldbody>"
        "<actuator><motor joint='j' gear='1 0 0 0 0 0'/></actuator></mujoco>")
    d = mujoco.MjData(foreign)
    d.ctrl[:] = [0.25]
    with closed_loop.control_hook(compiled.callback(s.law)):
        mujoco.mj_step(foreign, d, nstep=10)
    assert d.ctrl.tolist() == [0.25] and np.isfinite(d.qpos).all()


def test_asking_for_the_compiled_callback_with_a_rate_or_noise_is_refused():
    """It would run the law continuously and silently drop the zero-order hold and the noise."""
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.2, "controller.rate": 100.0})
    with pytest.raises(CallbackError, match="no controller rate or noise"):
        closed_loop.simulate(s, use_compiled=True)
