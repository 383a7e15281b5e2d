"""The MuJoCo closed loop against the rolling and paper models; callback hygiene; divergence."""

import warnings

import mujoco
import numpy as np
import pytest

from spherebot_mj import scenario, so3
from spherebot_mj.checks import metrics
from spherebot_mj.errors import CallbackError, DivergenceError, LawError
from spherebot_mj.sim import closed_loop, ideal, model

from .. import laws
from ..conftest import quiet


def attitude_gap_deg(a, b):
    return np.degrees(np.linalg.norm(so3.logm(np.swapaxes(a.rotation, 1, 2) @ b.rotation), axis=1))


@pytest.mark.parametrize("name", ["paper-a", "paper-b"])
def test_mujoco_follows_the_rolling_model_over_the_whole_run(paper_runs, name):
    mj, ro = paper_runs[name]["mujoco"], paper_runs[name]["rolling"]
    assert np.array_equal(mj.t, ro.t)
    # Position: the soft contact shortens the rolling lever by half the penetration, a
    # relative speed error pen / (2 r); over the path travelled that bounds the drift.
    # Allow twice that bound (here ~5 mm; measured ~1.1 mm).
    pen, r = mj.extras["penetration"].max(), mj.scenario.robot.radius
    path = np.sum(np.linalg.norm(np.diff(ro.position[:, :2], axis=0), axis=1))
    dpos = np.linalg.norm(mj.position[:, :2] - ro.position[:, :2], axis=1)
    assert dpos.max() < 2 * pen / (2 * r) * path, (dpos.max(), path)
    # Attitude and angular velocity: 1 degree and 2 % of the final 1 rad/s spin
    # (measured 0.22 degree and 0.004 rad/s).
    assert attitude_gap_deg(mj, ro).max() < 1.0
    assert np.abs(mj.angular_velocity - ro.angular_velocity).max() < 0.02


@pytest.mark.parametrize("name", ["paper-a", "paper-b"])
def test_friction_utilization_matches_mu_required_while_rolling(paper_runs, name):
    mj, ro = paper_runs[name]["mujoco"], paper_runs[name]["rolling"]
    s = mj.scenario
    slip = mj.extras["slip_speed"]
    assert slip.max() < s.checks.slip_tolerance  # nothing slips: the comparison applies
    util = mj.extras["friction_utilization"]
    predicted = ro.extras["mu_required"] / s.contact.friction
    assert predicted.max() > 0.3  # a real load on the friction
    # 0.005 is ~1 % of the peak utilization (measured difference 2e-4).
    np.testing.assert_allclose(util, predicted, atol=0.005)
    assert mj.extras["contact_count"].min() == 1


@pytest.mark.parametrize("name", ["paper-a", "paper-b"])
def test_mujoco_and_rolling_models_reach_the_papers_equilibrium_set(paper_runs, name):
    for kind in ("mujoco", "rolling", "paper"):
        tr = paper_runs[name][kind]
        assert metrics.position_error(tr)[-1] < 1e-4
        assert metrics.spin_error(tr)[-1] < 1e-4


def test_shrinking_mass_approaches_the_paper_model():
    """The gap to the paper's model scales with m r^2 / J: it must shrink as m does."""
    gaps = []
    for mass in (1.0, 0.1, 0.01):
        s = quiet("paper-a", **{"robot.mass": mass, "simulation.duration": 20.0})
        mj, pa = closed_loop.simulate(s), ideal.simulate(s, "paper")
        gaps.append(np.linalg.norm(mj.position[:, :2] - pa.position[:, :2], axis=1).max())
    assert gaps[0] > 5 * gaps[1] > 25 * gaps[2]  # roughly proportional to m (measured 0.27, 0.029, 0.0038 m)
    assert gaps[2] < 0.01


def test_determinism_bit_identical():
    s = scenario.load("paper-b").replace(**{"simulation.duration": 5.0})
    a, b = closed_loop.simulate(s), closed_loop.simulate(s)
    for key in ("position", "rotation", "angular_velocity", "torque"):
        assert np.array_equal(getattr(a, key), getattr(b, key))
    for key in a.extras:
        assert np.array_equal(a.extras[key], b.extras[key], equal_nan=True)


def test_initial_state_rolls_without_slip():
    s = scenario.load("paper-a").replace(**{
        "initial.angular_velocity": [1.0, -2.0, 0.5], "simulation.duration": 0.5,
    })
    mj = closed_loop.simulate(s)
    assert mj.extras["slip_speed"][0] < 1e-9
    assert mj.extras["slip_speed"].max() < s.checks.slip_tolerance


def test_controller_exception_removes_the_callback_and_compiling_works():
    s = scenario.load("paper-a").replace(**{"simulation.duration": 0.1,
                                            "controller.law": laws.spec("broken")})
    with pytest.raises(LawError, match="law '.*broken' raised ZeroDivisionError: controller bug at "
                                       "t = 0.0000 s") as info:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # its real error first, not "runs as a Python callback"
            closed_loop.simulate(s)
    assert isinstance(info.value.__cause__, ZeroDivisionError)
    assert mujoco.get_mjcb_control() is None
    model.compile_model(s)  # would fail if a Python callback were still installed
    closed_loop.simulate(scenario.load("paper-a").replace(**{"simulation.duration": 0.1}))  # hook free


def test_control_hook_is_exclusive_and_restored():
    with closed_loop.control_hook(lambda m, d: None):
        with pytest.raises(CallbackError, match="held"):
            with closed_loop.control_hook(lambda m, d: None):
                pass
    assert mujoco.get_mjcb_control() is None


def test_divergence_is_reported_not_returned():
    """An explicit damping gain too stiff for a 50 ms step: it diverges after a few steps."""
    s = scenario.load("paper-a").replace(**{"simulation.timestep": 0.05, "simulation.sample_rate": 20.0,
                                            "controller.kv": 50.0})
    with pytest.raises(DivergenceError, match=r"diverged at t = .*simulation\.timestep") as info:
        closed_loop.simulate(s)
    assert "\n" not in str(info.value)
    partial = info.value.partial
    assert partial is not None and 0 < len(partial) < s.n_samples
    assert np.all(np.isfinite(partial.position))
    assert mujoco.get_mjcb_control() is None


def test_the_callback_sees_mujoco_state_as_the_models_do():
    """The torque MuJoCo applied at each sample equals the paper's law on the recorded state,
    evaluated by an independent transcription (tests/laws.py:paper_copy, not the package's
    law) from the recorded position, attitude and body angular velocity: a mix-up of body
    and world frames, of quaternion order or of the recording instant would show."""
    s = scenario.load("paper-b").replace(**{"simulation.duration": 2.0, "controller.kp": 3.0})
    for integrator in ("rk4", "implicitfast"):
        mj = closed_loop.simulate(s.replace(**{"simulation.integrator": integrator}))
        J1, J2, J3 = s.robot.inertia
        expect = np.array([laws.paper_copy(p[0], p[1], tuple(R.ravel()), tuple(w), s.robot.radius,
                                           J1, J2, J3, kp=3.0, kv=1.0)
                           for p, R, w in zip(mj.position, mj.rotation, mj.angular_velocity)])
        # rounding: another order of operations, and R from the normalized quaternion
        np.testing.assert_allclose(mj.torque, expect, rtol=0, atol=1e-12)


def test_torque_limits_are_applied_by_mujoco():
    s = scenario.load("paper-a").replace(**{
        "actuators.torque_limit": 0.2, "simulation.duration": 3.0,
    })
    mj = closed_loop.simulate(s)
    assert np.abs(mj.torque).max() <= 0.2 + 1e-12
    assert np.isclose(np.abs(mj.torque).max(), 0.2)  # the limit binds for the paper's gains


def test_a_ball_that_cannot_rest_on_the_floor_is_one_line_before_the_run():
    """A timestep of 1 s: the ball falls through the floor while settling, before the run (the
    run used to start from that bogus height)."""
    s = scenario.load("paper-a").replace(**{"simulation.timestep": 1.0, "simulation.sample_rate": 1.0})
    with pytest.raises(DivergenceError, match="does not settle .*simulation.timestep") as info:
        closed_loop.simulate(s)
    assert "\n" not in str(info.value)
