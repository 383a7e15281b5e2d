"""Laws with state (control/state.py): the declaration, the state integrated on every path
(the ODE's DOP853 in the idealized models, forward Euler once an update in MuJoCo's held
controller, single runs and the batched engine), reset per run and never shared by robots.
Failures (raise, NaN, the wrong count) on every path: tests/test_law_failures.py."""

import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj.control import registry
from spherebot_mj.control.law import from_function
from spherebot_mj.control.state import Memory, law_state
from spherebot_mj.errors import EngineError, LawError, ScenarioError
from spherebot_mj.sim import closed_loop, engine, ideal, mjx_engine

from .. import state_laws as laws


def law_s(**changes):
    return sb.load_scenario("paper-a", **{"simulation.duration": 1.0, **changes})


def test_the_declaration_rides_on_the_function_and_the_law_reads_it():
    law = registry.resolve(laws.spec("clock"))
    assert law.state_names == ("clock",) and law.state0 == (0.5,) and law.param_names == ("speed",)
    both = registry.resolve(laws.spec("with_momentum"))
    assert both.uses_momentum and both.state_names == ("h",) and both.param_names == ()
    assert all(not registry.resolve(n).stateful for n in registry.names() if n != "los-integral")
    assert laws.clock(0, 0, None, None, (0.5,)) == (0.0, 0.0, 0.0, 1.0)  # still a plain function


@pytest.mark.parametrize("source, words", [
    ("def f(x, y, R, w, state, k=1.0):\n    return 0, 0, 0\n", "takes 'state' but declares none"),
    ("@law_state(('a',))\ndef f(x, y, R, w, k=1.0):\n    return 0, 0, 0, 0\n", "takes no 'state' parameter"),
    ("@law_state(('a',))\ndef f(x, y, R, w, k, state):\n    return 0, 0, 0, 0\n",
     "state must come right after w"),
    ("@law_state(('a',))\ndef f(x, y, R, w, state, wheel_momentum):\n    return 0, 0, 0, 0\n",
     "wheel_momentum must come right after w"),
])
def test_a_declaration_and_a_signature_that_disagree_are_one_line(source, words):
    space = {"law_state": law_state}
    exec(source, space)
    with pytest.raises(ScenarioError, match=words) as info:
        from_function("f", space["f"])
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("names, initial, words", [
    ("ix", None, "give a tuple of component names"), (("a", "a"), None, "repeat"),
    (("a", "b"), (1.0,), "one finite number per component"), (("a",), (float("nan"),), "finite"),
])
def test_a_bad_declaration_is_one_line(names, initial, words):
    with pytest.raises(ScenarioError, match=words):
        law_state(names, initial=initial)


def test_the_held_state_is_forward_euler_once_an_update():
    """z_{k+1} = z_k + dt dz_k: the clock's state after k updates of dt is 0.5 + k dt (the sum
    of k steps), and what a call used is the state before its update."""
    m = Memory(registry.resolve(laws.spec("clock")), dt=0.01)
    z = 0.5
    for _ in range(300):
        assert m(0.0, 0.0, (1, 0, 0, 0, 1, 0, 0, 0, 1), (0, 0, 0), (2.0,)) == (0.0, 0.0, 0.0)
        assert m.used == (z,) and m.rate == (2.0,)
        z += 0.01 * 2.0
    assert m.z == (z,) and z == pytest.approx(0.5 + 300 * 0.02, abs=1e-12)


@pytest.mark.parametrize("rate", [None, 100.0])
def test_mujoco_advances_the_state_at_every_update_and_records_it(rate):
    """Every physics step (1 ms) without a rate; at 100 Hz with one: the state recorded at a
    sample is the one the torque in force was computed with, 0.5 + t_k at its update t_k."""
    s = law_s(**{"controller.law": laws.spec("clock"), "controller.rate": rate})
    tr = closed_loop.simulate(s)
    period = 0.001 if rate is None else 0.01
    updated = np.floor(tr.t / period + 1e-9) * period
    assert tr.extras["law_state"].shape == (len(tr), 1)
    assert np.abs(tr.extras["law_state"][:, 0] - (0.5 + updated)).max() < 1e-9
    assert tr.info["controller"]["path"] == "python"


def test_the_idealized_models_integrate_the_state_with_theirs():
    s = law_s(**{"controller.law": laws.spec("integral_of_position"), "simulation.duration": 5.0})
    from scipy.integrate import cumulative_trapezoid

    for model in ("paper", "rolling"):
        tr = ideal.simulate(s, model)
        integral = cumulative_trapezoid(tr.position[:, :2], tr.t, axis=0, initial=0.0)
        assert np.abs(tr.extras["law_state"] - integral).max() < 2e-4  # the 100 Hz grid's trapezoid
        assert np.abs(tr.extras["law_state"][-1]).max() > 1.0  # it did integrate something


def test_the_state_is_reset_per_run():
    s = law_s(**{"controller.law": laws.spec("integral_of_position")})
    a, b = closed_loop.simulate(s), closed_loop.simulate(s)
    assert np.array_equal(a.extras["qpos"], b.extras["qpos"])
    assert np.array_equal(a.extras["law_state"], b.extras["law_state"])
    r1, r2 = ideal.simulate(s, "rolling"), ideal.simulate(s, "rolling")
    assert np.array_equal(r1.extras["law_state"], r2.extras["law_state"])


def _estimated(s):
    import dataclasses

    from spherebot_mj.scenario.sensing import Sensing

    return dataclasses.replace(s.replace(**{"simulation.duration": 1.0}),
                               sensing=Sensing(state="estimated", rate=200.0, gyro_bias=(0.05, 0.0, 0.0)))


@pytest.mark.parametrize("law, on", [("los-integral", "truth"), (laws.spec("integral_of_position"), "truth"),
                                     ("los-integral", "estimate")])
def test_robots_of_a_batch_never_share_their_state(law, on):
    """Two robots of one batch, different starts: each gets its own single run, bit for bit
    (the built-in on arrays at once; a user's law robot by robot; on the estimate, each robot's
    law with its own state beside its own estimator, sim/sensed_batch.py)."""
    a = law_s(**{"controller.law": law, "ground.slope_deg": 5.0})
    a = _estimated(a) if on == "estimate" else a
    b = a.replace(**{"initial.position": [-2.0, 1.0]})
    res = engine.simulate_batch([a, b], record=True)
    for j, s in enumerate((a, b)):
        tr = closed_loop.simulate(s)
        assert res.diverged[j] is None
        assert np.array_equal(res.qpos[j], tr.extras["qpos"])
        assert np.array_equal(res.law_state[j], tr.extras["law_state"])
    assert not np.array_equal(res.law_state[0], res.law_state[1])


def test_a_law_with_hidden_state_besides_its_declared_one_is_refused():
    s = law_s(**{"controller.law": laws.spec("hidden")})
    for run in (lambda: ideal.simulate(s, "rolling"), lambda: closed_loop.simulate(s)):
        with pytest.raises(LawError, match="not a pure function of its arguments"):
            run()


def test_mjx_refuses_a_law_with_state_in_one_line():
    with pytest.raises(EngineError, match=r"law 'los-integral' has state \(ix, iy\).*--engine mujoco"):
        mjx_engine.check_supported(law_s(**{"controller.law": "los-integral"}))


def test_the_compiled_callback_is_not_asked_to_run_it():
    from spherebot_mj.errors import CallbackError

    s = law_s(**{"controller.law": "los-integral"})
    with pytest.raises(CallbackError, match="law with state"):
        closed_loop.simulate(s, use_compiled=True)


def test_a_law_with_state_reads_the_estimate():
    """[sensing] state = "estimated": the law's state integrates the position it is given, the
    belief (recorded as of the last update), not the truth."""
    import dataclasses

    from scipy.integrate import cumulative_trapezoid

    from spherebot_mj.scenario.sensing import Sensing

    s = law_s(**{"controller.law": laws.spec("integral_of_position"), "simulation.duration": 2.0})
    s = dataclasses.replace(s, sensing=Sensing(state="estimated", rate=1000.0, gyro_bias=(0.05, 0.0, 0.0)))
    tr = closed_loop.simulate(s)
    believed = cumulative_trapezoid(tr.extras["belief_position"], tr.t, axis=0, initial=0.0)
    truth = cumulative_trapezoid(tr.position[:, :2], tr.t, axis=0, initial=0.0)
    # measured: 4.3e-4 m s from the belief (the 100 Hz grid's trapezoid), 0.026 from the truth
    assert np.abs(tr.extras["law_state"] - believed).max() < 1e-3
    assert np.abs(tr.extras["law_state"] - truth).max() > 1e-2


def test_with_reaction_wheels_the_state_comes_after_the_momentum_and_runs_everywhere():
    """The wheels' momentum is conserved with no torque (h0 = I_a w1 = 0.0025 N m s from w1 = 0.5
    rad/s): the state integrating its first component is h0 t in the rolling model and MuJoCo;
    the built-in runs through the wheels in both models and the batched engine (bit for bit)."""
    s = sb.load_scenario("wheels-los-a", **{"controller.law": laws.spec("with_momentum"),
                                            "simulation.duration": 1.0,
                                            "initial.angular_velocity": [0.5, 0, 0]})
    for tr in (ideal.simulate(s, "rolling"), closed_loop.simulate(s)):
        assert tr.extras["law_state"][-1, 0] == pytest.approx(0.0025 * tr.t[-1], rel=1e-6)
    s = sb.load_scenario("wheels-los-a", **{"controller.law": "los-integral", "simulation.duration": 2.0})
    rolling, mj = ideal.simulate(s, "rolling"), closed_loop.simulate(s)
    np.testing.assert_allclose(mj.extras["law_state"][-1], rolling.extras["law_state"][-1], rtol=1e-3)
    res = engine.simulate_batch([s, s.replace(**{"initial.position": [-1.0, 2.0]})], record=True)
    assert np.array_equal(res.law_state[0], mj.extras["law_state"])
