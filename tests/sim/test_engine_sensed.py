"""The batched engine runs laws on the estimate through the compiled callback: each robot its own
sensing buffer, and every robot's run the single run's bit for bit."""

import numpy as np
import pytest

from spherebot_mj.errors import EngineError
from spherebot_mj.sim import closed_loop, engine, mjx_engine

from ..conftest import quiet


@pytest.mark.parametrize("name, integrator", [("odometry-patch-paper-a", "rk4"),
                                              ("imu-fix-los-a", "implicitfast")])
def test_a_batch_on_the_estimate_is_its_single_runs_bit_for_bit(name, integrator):
    """Three robots of one batch, different seeds, biases and latency (one buffer each; a shared
    state would mix their beliefs), against the compiled single run of each."""
    base = quiet(name, **{"simulation.duration": 1.0, "simulation.integrator": integrator})
    batch = [base, base.replace(**{"sensing.gyro_bias": [0.0, 0.0, 0.0], "sensing.seed": 3}),
             base.replace(**{"sensing.latency": 0.01})]
    r = engine.simulate_batch(batch, record=True)
    assert r.qpos is not None and r.qvel is not None
    for j, s in enumerate(batch):
        tr = closed_loop.simulate(s)
        assert tr.info["controller"]["path"] == "compiled"
        assert np.array_equal(r.qpos[j], tr.extras["qpos"]) and np.array_equal(r.qvel[j], tr.extras["qvel"])
    assert not np.array_equal(r.qpos[0], r.qpos[1])


def test_mjx_refuses_the_estimate_in_one_line():
    s = quiet("imu-los-a", **{"simulation.duration": 0.1})
    with pytest.raises(EngineError) as info:
        mjx_engine.check_supported(s)
    assert "estimated" in str(info.value) and "\n" not in str(info.value)
