"""Controller rate (zero-order hold) and measurement noise, on both simulation paths."""

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.errors import ScenarioError
from spherebot_mj.sim import closed_loop, engine

NOISE = {"controller.noise_position": 0.01, "controller.noise_attitude": 0.01,
         "controller.noise_angular_velocity": 0.02, "controller.noise_seed": 3}


def base(**kw):
    return scenario.load("paper-a").replace(**{"simulation.duration": 3.0, **kw})


@pytest.mark.parametrize("integrator", ["implicitfast", "rk4"])
def test_engine_matches_single_run_bit_for_bit_with_hold_and_noise(integrator):
    s = base(**{"simulation.integrator": integrator, "controller.rate": 100.0, **NOISE})
    scs = [s, s.replace(**{"controller.noise_seed": 4, "robot.mass": 5.0})]
    res = engine.simulate_batch(scs, record=True)
    for i, sc_ in enumerate(scs):
        mj = closed_loop.simulate(sc_)
        assert np.array_equal(res.qpos[i], mj.extras["qpos"])
        # diagnostics at the sample's state (RK4: forwarded there), Newton against the contact
        # force: to the solver's convergence (see test_engine.py)
        a, b = res.friction_utilization[i], mj.extras["friction_utilization"]
        both = np.isfinite(a) & np.isfinite(b)
        assert both.mean() > 0.8
        np.testing.assert_allclose(a[both], b[both], atol=1e-5)


def test_zero_order_hold_holds_the_torque():
    tr = closed_loop.simulate(base(**{"controller.rate": 10.0}))  # 10 Hz: 100 steps per update
    tau = tr.torque[:-1]  # sampled at 100 Hz: constant over 10 samples
    changes = np.flatnonzero(np.any(np.diff(tau, axis=0) != 0, axis=1)) + 1
    assert set(changes) <= set(range(10, len(tau), 10)) and len(changes) > 20


def test_hold_of_one_step_equals_the_plain_callback_for_implicitfast():
    s = base(**{"simulation.integrator": "implicitfast"})
    a = closed_loop.simulate(s)
    b = closed_loop.simulate(s.replace(**{"controller.rate": 1000.0}))
    assert np.array_equal(a.extras["qpos"], b.extras["qpos"])


def test_noise_is_seeded_and_does_something():
    s = base(**NOISE)
    a, b = closed_loop.simulate(s), closed_loop.simulate(s)
    c = closed_loop.simulate(s.replace(**{"controller.noise_seed": 9}))
    clean = closed_loop.simulate(base())
    assert np.array_equal(a.extras["qpos"], b.extras["qpos"])
    assert not np.array_equal(a.extras["qpos"], c.extras["qpos"])
    gap = np.abs(a.extras["qpos"] - clean.extras["qpos"]).max()
    assert 1e-5 < gap < 0.1  # noise of 1 cm and 0.01 rad perturbs, but does not wreck, the run


def test_rate_must_divide_the_physics_rate():
    with pytest.raises(ScenarioError, match="controller.rate = 300 Hz must divide"):
        base(**{"controller.rate": 300.0})
    with pytest.raises(ScenarioError, match="controller.noise_position = -0.1: must be >= 0"):
        base(**{"controller.noise_position": -0.1})


def test_take_gives_the_draws_that_next_gives_across_blocks():
    from spherebot_mj.control.sensing import BLOCK, Noise

    a, b = Noise(7), Noise(7)
    one_by_one = np.array([a.next() for _ in range(2 * BLOCK + 5)])
    bulk = np.vstack([b.take(3), b.take(BLOCK), b.take(BLOCK + 2)])
    assert np.array_equal(one_by_one, bulk)
    assert np.array_equal(a.next(), b.next())
