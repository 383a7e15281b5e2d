"""Robots whose law reads the estimate, in the batched engine: each has its own estimator, so a
robot's run in a batch is its own single run (sim/sensed.py), bit for bit: the same code on the
same numbers, the gyro read at the step's state and the accelerometer as the step before left it."""

import numpy as np
import pytest

from spherebot_mj.sim import closed_loop, engine

from ..conftest import quiet


def robots(integrator, duration=1.0):
    """Three estimated robots that differ in everything the estimator keeps: bias, noise seed,
    fixes (with latency), the control latency, the law, and a start on the wet strip."""
    base = {"simulation.duration": duration, "simulation.integrator": integrator}
    return [
        quiet("odometry-patch-paper-a", **base, **{"sensing.gyro_bias": [0.01, 0.0, 0.02]}),
        quiet("odometry-patch-paper-a", **base, **{"sensing.fix_rate": 10.0, "sensing.seed": 3,
                                                   "initial.position": [2.0, 1.0]}),  # on the strip
        quiet("odometry-patch-paper-a", **base, **{"sensing.latency": 0.003, "sensing.fix_rate": 50.0,
                                                   "sensing.fix_latency": 0.02, "sensing.seed": 9}),
    ]


@pytest.mark.parametrize("integrator", ["implicitfast", "euler", "rk4"])
def test_each_robot_of_a_batch_is_its_own_single_run_bit_for_bit(integrator):
    batch = robots(integrator)
    res = engine.simulate_batch(batch, nthread=2)
    assert res.diverged == [None, None, None] and res.belief is not None
    for j, s in enumerate(batch):
        tr = closed_loop.simulate(s)
        assert np.array_equal(res.qpos[j], tr.extras["qpos"]), j
        assert np.array_equal(res.qvel[j], tr.extras["qvel"]), j
        assert np.array_equal(res.belief[j, :, 0:2], tr.extras["belief_position"]), j
        assert np.array_equal(res.belief[j, :, 2:6], tr.extras["belief_quaternion"]), j
        assert np.array_equal(res.belief[j, :, 6:9], tr.extras["belief_gyro_bias"]), j
        assert np.array_equal(res.belief[j, :, 12], tr.extras["belief_fixes"]), j
    # the robots differ (the test would not see shared state otherwise): beliefs and paths apart
    assert np.abs(res.belief[0, -1, 0:2] - res.belief[2, -1, 0:2]).max() > 1e-3
    assert res.belief[1, -1, 12] == 11 and res.belief[0, -1, 12] == 0  # 10 Hz, t = 0 to 1 s; none


def test_a_robot_alone_and_among_others_is_the_same():
    """Batch-safe: robot 1's run does not depend on who else is in its batch, nor on its place."""
    batch = robots("implicitfast", duration=0.5)
    alone = engine.simulate_batch([batch[1]], nthread=1)
    among = engine.simulate_batch([batch[2], batch[1], batch[0]], nthread=2)
    assert np.array_equal(alone.qpos[0], among.qpos[1])
    assert np.array_equal(alone.belief[0], among.belief[1])


def test_estimated_and_truth_robots_do_not_share_a_batch():
    e = quiet("odometry-patch-paper-a", **{"simulation.duration": 0.1})
    t = quiet("patch-paper-a", **{"simulation.duration": 0.1, "controller.rate": 200.0})
    assert engine.structure_key(e) != engine.structure_key(t)
    with pytest.raises(ValueError, match="must share"):
        engine.simulate_batch([e, t])


def test_a_failing_law_stops_its_robot_only_with_the_single_runs_message():
    """A law on the estimate that returns NaN mid-run stops that robot (law_failed, the reason the
    single run raises), and its batch-mate runs on as alone."""
    from spherebot_mj.errors import LawError

    from ..laws import spec as law_spec

    base = {"simulation.duration": 3.0, "simulation.integrator": "implicitfast"}
    bad = quiet("odometry-patch-paper-a", **base, **{"controller.law": law_spec("nan_after")})
    good = quiet("odometry-patch-paper-a", **base, **{"controller.law": law_spec("nan_after"),
                                                      "initial.position": [-4.0, 3.0]})  # never past x_max
    res = engine.simulate_batch([bad, good], nthread=2)
    assert res.law_failed == [True, False] and res.diverged[1] is None
    with pytest.raises(LawError) as info:
        closed_loop.simulate(bad)
    assert str(info.value) == f"{bad.name}/mujoco: {res.diverged[0]}"
    assert np.isnan(res.belief[0, -1]).all()  # nothing believed after it stopped
    assert np.array_equal(res.qpos[1], closed_loop.simulate(good).extras["qpos"])


def test_robots_with_wheels_on_the_estimate_run_on_their_python_estimators_bit_for_bit():
    """Reaction wheels on the estimate (no compiled callback for their encoders and drive): the
    batched engine runs each robot's Python estimator and the single run's callback, so each robot
    is its own single run, qpos and belief bit for bit."""
    import dataclasses

    from spherebot_mj import scenario
    from spherebot_mj.scenario.sensing import Sensing

    s = scenario.load("wheels-los-a").replace(**{"simulation.duration": 0.5})
    s = dataclasses.replace(s, sensing=Sensing(state="estimated", rate=200.0, gyro_bias=(0.01, 0.0, 0.0)))
    b = s.replace(**{"initial.position": [-2.0, 1.0]})
    res = engine.simulate_batch([s, b], record=True)
    for j, one in enumerate((s, b)):
        tr = closed_loop.simulate(one)
        assert res.diverged[j] is None
        assert np.array_equal(res.qpos[j], tr.extras["qpos"])
        assert np.array_equal(res.belief[j, :, 0:2], tr.extras["belief_position"])
