"""The batched sweep engine against the single-run callback path."""

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.sim import closed_loop, engine

from ..conftest import quiet


def three(integrator, duration=5.0, law="paper"):
    gain = {"paper": {"controller.kp": 8.0}, "los": {"controller.sigma": 0.8, "controller.mass": 3.0}}[law]
    base = scenario.load("paper-a").replace(**{"simulation.integrator": integrator,
                                               "simulation.duration": duration, "controller.law": law})
    return [base,
            quiet("paper-b", **{"simulation.integrator": integrator, "simulation.duration": duration,
                                "controller.law": law, "robot.mass": 2.0, "contact.friction": 0.3}),
            base.replace(**{**gain, "initial.angular_velocity": [0.5, 0.0, -1.0],
                            "actuators.torque_limit": 1.5})]


@pytest.mark.parametrize("integrator,compiled,law", [
    ("implicitfast", True, "paper"), ("euler", True, "paper"), ("rk4", True, "paper"),
    ("implicit", True, "paper"), ("implicitfast", False, "paper"), ("euler", False, "paper"),
    ("rk4", True, "los"), ("implicitfast", False, "los"),
])
def test_bit_identical_to_the_callback_path(integrator, compiled, law):
    """The compiled engine for every integrator; the numpy one where the controller runs
    once a step."""
    scs = three(integrator, law=law)
    res = engine.simulate_batch(scs, record=True, use_compiled=compiled)
    for i, s in enumerate(scs):
        mj = closed_loop.simulate(s, use_compiled=False)  # the Python callback, not the engine's C
        assert np.array_equal(res.qpos[i], mj.extras["qpos"])
        assert np.array_equal(res.qvel[i], mj.extras["qvel"])
        # Diagnostics by Newton (F = m (a - g)) and the contact midpoint, against mj_contactForce,
        # where both are defined; off the floor both are NaN (the masks may differ at the
        # sample where a contact opens or closes: MuJoCo keeps a contact of zero force there).
        for key in ("slip_speed", "friction_utilization"):
            a, b = getattr(res, key)[i], mj.extras[key]
            both = np.isfinite(a) & np.isfinite(b)
            assert both.mean() > 0.8 and (np.isfinite(a) == np.isfinite(b)).mean() > 0.98
            # 1e-5: qacc and the contact force agree to the constraint solver's convergence
            # (measured 3e-6 while sliding), not to round-off; under the los law's larger
            # torques, sliding at mu = 0.3, measured 1.8e-5 at one sample: 5e-5 there.
            np.testing.assert_allclose(a[both], b[both], atol=1e-5 if law == "paper" else 5e-5)
        assert res.diverged[i] is None


@pytest.mark.filterwarnings("ignore:.*below 3.75 kg")  # the light robot of three(), meant so
def test_numpy_engine_rk4_within_first_order_of_the_callback_path():
    """RK4 evaluates the callback at 4 stages; the numpy engine holds it over the step.

    The difference is first order in the timestep; measured 1.4e-3 in qpos and 0.033 rad/s in
    qvel over 5 s at 1 ms (during the transient), while final errors converge to 1e-6 either
    way. We allow 5e-3 and 0.05.
    """
    gaps = {}
    for dt in (0.001, 0.0005):
        scs = [x.replace(**{"simulation.timestep": dt}) for x in three("rk4", duration=2.0)]
        res = engine.simulate_batch(scs, record=True, use_compiled=False)
        gaps[dt] = max(np.abs(res.qpos[i] - closed_loop.simulate(s).extras["qpos"]).max()
                       for i, s in enumerate(scs))
    assert gaps[0.001] < 5e-3
    # first order: halving the timestep halves the gap (2 for first order, 16 for RK4's own)
    assert 1.6 < gaps[0.001] / gaps[0.0005] < 2.5, gaps


@pytest.mark.parametrize("law", ["paper", "los"])
def test_compiled_and_numpy_engines_agree_bit_for_bit(law):
    """Also the diagnostics: the compiled engine's captured acceleration is the very qacc the
    numpy engine reads after a single step."""
    scs = three("implicitfast", duration=2.0, law=law)
    a = engine.simulate_batch(scs, record=True, use_compiled=True)
    b = engine.simulate_batch(scs, record=True, use_compiled=False)
    assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.qvel, b.qvel)
    for key in ("position_error", "spin_error", "los_tilt_deg", "slip_speed", "friction_utilization"):
        assert np.array_equal(getattr(a, key), getattr(b, key), equal_nan=True), key


def test_results_do_not_depend_on_thread_count():
    scs = three("implicitfast", duration=2.0)
    a = engine.simulate_batch(scs, nthread=1, record=True)
    b = engine.simulate_batch(scs, nthread=2, record=True)
    assert np.array_equal(a.qpos, b.qpos) and np.array_equal(a.position_error, b.position_error)


def test_divergence_is_a_result_not_a_crash():
    good = scenario.load("paper-a").replace(**{"simulation.duration": 6.0,
                                               "simulation.integrator": "implicitfast"})
    bad = good.replace(**{"controller.kv": 1e5})
    res = engine.simulate_batch([good, bad])
    assert res.diverged[0] is None
    assert res.diverged[1] is not None and "diverged by t =" in res.diverged[1]  # within the interval
    assert "MuJoCo reset the simulation" in res.diverged[1]
    assert np.isfinite(res.position_error[0]).all()


def test_mixed_structures_are_refused():
    a = scenario.load("paper-a")
    with pytest.raises(ValueError, match="share"):
        engine.simulate_batch([a, a.replace(**{"simulation.timestep": 0.002})])


def test_compiled_engine_refuses_what_it_cannot_do():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.1})
    with pytest.raises(ValueError, match="use_compiled=False"):
        engine.simulate_batch([s], use_compiled=True, controls=np.zeros((1, 100, 3)))
    with pytest.raises(ValueError, match="use_compiled=False"):
        engine.simulate_batch([s.replace(**{"controller.rate": 50.0})], use_compiled=True)
