"""The compiled callback of a law on the estimate against the Python one: the same sensors,
estimator, hold and latency queue, so the same runs bit for bit."""

import mujoco
import numpy as np
import pytest

from spherebot_mj.control import compiled, compiled_sensed
from spherebot_mj.errors import LawError
from spherebot_mj.sim import closed_loop, model, sensed

from .. import laws
from ..conftest import quiet

ALL = {"sensing.fix_rate": 40.0, "sensing.fix_latency": 0.02, "sensing.fix_dropout": 0.3,
       "sensing.fix_gaps": [[0.5, 1.0]], "sensing.gyro_bias_walk": 1e-3, "sensing.accel_bias_walk": 1e-2,
       "sensing.latency": 0.012}


def both(s):
    py = closed_loop.simulate(s, use_compiled=False)
    cc = closed_loop.simulate(s, use_compiled=True)
    assert (py.info["controller"]["path"], cc.info["controller"]["path"]) == ("python", "compiled")
    return py, cc


def same(a, b):
    for key in ("qpos", "qvel", "belief_position", "belief_quaternion", "belief_gyro_bias",
                "belief_angular_velocity", "belief_fixes"):
        assert np.array_equal(a.extras[key], b.extras[key]), key
    assert np.array_equal(a.torque, b.torque)


@pytest.mark.parametrize("name", ["imu-los-a", "odometry-patch-paper-a"])
@pytest.mark.parametrize("integrator", ["rk4", "implicitfast"])
def test_compiled_and_python_give_the_same_run(name, integrator):
    """RK4 (the built-ins') calls the callback 4 times a step, the last at the next step's time;
    implicitfast once: both count the steps as the Python callback's clock does."""
    s = quiet(name, **{"simulation.duration": 2.0, "simulation.integrator": integrator})
    py, cc = both(s)
    same(py, cc)
    assert np.abs(py.extras["belief_position"][-1]).max() > 0  # it moved: a run worth comparing


def test_every_sensing_feature_the_same_compiled():
    """Fixes late, lost and in a gap, the biases walking, the torque 12 ms late (queued)."""
    s = quiet("imu-fix-los-a", **{"simulation.duration": 2.0, **ALL})
    py, cc = both(s)
    same(py, cc)
    fixes = cc.extras["belief_fixes"][-1]
    assert 0 < fixes < 2.0 * 40 * 0.75  # some lost, none in the gap
    assert not np.array_equal(cc.torque[1], closed_loop.simulate(
        s.replace(**{"sensing.latency": 0.0}), use_compiled=True).torque[1])  # the latency matters


def test_a_failing_law_stops_both_paths_alike():
    x0 = quiet("imu-los-a").initial.position[0]
    s = quiet("imu-los-a", **{"controller.law": laws.spec("nan_after"), "controller.x_max": x0 + 0.05,
                              "simulation.duration": 6.0})
    with pytest.raises(LawError) as py:
        closed_loop.simulate(s, use_compiled=False)
    with pytest.raises(LawError) as cc:
        closed_loop.simulate(s, use_compiled=True)
    assert str(py.value) == str(cc.value)
    assert len(py.value.partial.t) == len(cc.value.partial.t) > 1


def test_runs_never_share_a_state_and_foreign_models_are_left_alone():
    """Two runs stepped in turn under one installed callback each keep their own buffer (as a
    batch's robots do); a model on the truth, and a run with no buffer, are left alone."""
    s = quiet("imu-los-a", **{"simulation.duration": 0.2})
    other = s.replace(**{"sensing.gyro_bias": [0.0, 0.0, 0.0]})
    alone = {}
    for sc in (s, other):
        alone[sc.sensing.gyro_bias] = closed_loop.simulate(sc, use_compiled=True).extras["qpos"][-1]
    runs = []
    for sc in (s, other):
        m = model.compile_model(sc)
        d = mujoco.MjData(m)
        q0, v0 = model.initial_state(sc, m)
        d.qpos[:], d.qvel[:] = q0, v0
        e = sensed.estimator_of(sc, q0)
        compiled_sensed.check(m, d, nvalues=len(sc.law.params))
        sensed.attach(e, m, d.userdata)
        mujoco.mj_forward(m, d)
        runs.append((sc, m, d, e))
    truth = quiet("los-a")
    mt = model.compile_model(truth)
    dt = mujoco.MjData(mt)
    bare = mujoco.MjData(runs[0][1])
    with closed_loop.control_hook(compiled_sensed.callback(s.law)):
        for _ in range(20):
            for _sc, m, d, _e in runs:
                mujoco.mj_step(m, d, nstep=10)
        dt.ctrl[:] = 7.0
        bare.ctrl[:] = 7.0
        mujoco.mj_step(mt, dt)
        mujoco.mj_step(runs[0][1], bare)
    assert dt.ctrl.tolist() == [7.0, 7.0, 7.0] and bare.ctrl.tolist() == [7.0, 7.0, 7.0]
    for sc, _, d, _ in runs:
        assert np.array_equal(d.qpos, alone[sc.sensing.gyro_bias])
    assert not np.array_equal(runs[0][2].qpos, runs[1][2].qpos)


def test_only_body_torques_on_the_estimate_compile():
    assert compiled_sensed.eligible(quiet("imu-los-a"))
    assert not compiled_sensed.eligible(quiet("los-a"))  # the truth: control/compiled.py's
    assert not compiled.eligible(quiet("imu-los-a"))  # and that one never runs on the estimate


def test_a_users_estimator_runs_compiled_and_in_python_alike():
    """A plug-in (tests/laws.py:dead_reckoning): loaded as a law is, compiled into the callback,
    the Python path running the same function; its belief is its state's first 9 words, and it
    differs from the built-in's (so the plug-in is what ran)."""
    s = quiet("imu-fix-los-a", **{"simulation.duration": 1.0,
                                  "sensing.estimator": laws.spec("dead_reckoning")})
    assert s.sensing.estimator.endswith("tests/laws.py:dead_reckoning")
    py, cc = both(s)
    for key in ("qpos", "belief_position", "belief_quaternion", "belief_angular_velocity"):
        assert np.array_equal(py.extras[key], cc.extras[key]), key
    assert np.isnan(cc.extras["belief_gyro_bias"]).all()  # the package does not know its bias
    built_in = closed_loop.simulate(s.replace(**{"sensing.estimator": "builtin"}), use_compiled=True)
    assert not np.array_equal(built_in.extras["belief_position"], cc.extras["belief_position"])
    gap = np.linalg.norm(cc.extras["belief_position"] - cc.position[:, :2], axis=1)
    assert gap.max() < 0.05  # it tracks, with fixes at 10 Hz


@pytest.mark.parametrize("spec, words", [("nowhere.py:fn", "no file"),
                                         ("estimator_wrong", "signature must be"),
                                         ("paper", "'builtin', or a function")])
def test_an_estimator_that_breaks_the_contract_is_refused_in_one_line(spec, words):
    from spherebot_mj.errors import ScenarioError

    spec = laws.spec(spec) if spec == "estimator_wrong" else spec
    with pytest.raises(ScenarioError, match=words) as info:
        quiet("imu-los-a", **{"sensing.estimator": spec})
    assert "sensing.estimator" in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("name", ["estimator_nan", "estimator_raises"])
def test_an_estimator_that_fails_stops_both_paths_alike(name):
    """An estimator that raises, or gives a belief that is not finite, stops the run as a failing
    law does: the same one line on both paths, at the same update, what came before kept."""
    s = quiet("imu-los-a", **{"simulation.duration": 1.0, "sensing.estimator": laws.spec(name)})
    with pytest.raises(LawError) as py:
        closed_loop.simulate(s, use_compiled=False)
    with pytest.raises(LawError) as cc:
        closed_loop.simulate(s, use_compiled=True)
    assert str(py.value) == str(cc.value)
    assert f"estimator '{s.sensing.estimator}' failed at t = 0.30" in str(cc.value)  # past 0.3 s
    assert len(py.value.partial.t) == len(cc.value.partial.t) > 1
