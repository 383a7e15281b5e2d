"""A law on the estimated state, in MuJoCo: the truth stays bit for bit, perfect sensors track
the truth within the estimator's discretisation, and odometry misses exactly what the ball slid."""

import dataclasses

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.errors import ScenarioError
from spherebot_mj.scenario.sensing import Sensing
from spherebot_mj.sim import closed_loop

from ..conftest import quiet

PERFECT = {"gyro_noise_density": 0.0, "accel_noise_density": 0.0, "kp": 0.0, "ki": 0.0}


def with_sensing(s, **keys):
    return dataclasses.replace(s, sensing=Sensing(**keys))


def belief_errors(tr):
    """The belief against the truth over the run: position (m) and attitude (deg), the worst."""
    dp = np.linalg.norm(tr.extras["belief_position"] - tr.position[:, :2], axis=1)
    cos = (np.einsum("nij,nij->n", tr.extras["belief_rotation"], tr.rotation) - 1.0) / 2.0
    return float(dp.max()), float(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))).max())


def test_state_truth_is_the_run_without_sensing_bit_for_bit():
    s = quiet("paper-a", **{"simulation.duration": 1.0})
    plain = closed_loop.simulate(s)
    truth = closed_loop.simulate(with_sensing(s, state="truth", gyro_bias=(0.1, 0.0, 0.0)))
    assert np.array_equal(plain.extras["qpos"], truth.extras["qpos"])
    assert np.array_equal(plain.torque, truth.torque)
    assert "belief_position" not in truth.extras
    assert "sensing" not in scenario.to_dict(s)  # a scenario without it writes none (same digest)


def slid(tr):
    """(N, 2) m: the integral of the contact point's slip velocity v - r (R w) x e3 (trapezoid on
    the output grid): what odometry, which assumes rolling without slip, cannot see."""
    from scipy.integrate import cumulative_trapezoid

    ww = np.einsum("nij,nj->ni", tr.rotation, tr.angular_velocity)
    slip = tr.extras["linear_velocity"][:, :2] - tr.scenario.robot.radius * np.stack([ww[:, 1], -ww[:, 0]], 1)
    return cumulative_trapezoid(slip, tr.t, axis=0, initial=0.0)


def test_perfect_sensors_track_the_truth_within_second_order_discretisation():
    """No noise, no bias, no filter gains: the belief is the gyro and odometry integrated by the
    trapezoid at the update rate, so its error falls 4 times as the rate doubles. On the plain
    floor the position belief misses only what the soft contact creeps (and its sink: the ball
    rolls on r less 0.37 mm), i.e. -gap = the integral of the slip velocity. Over 3 s of paper-a
    at 1 kHz: the attitude within 0.01 deg (measured 0.0014), the gap minus the creep within
    2e-5 m (measured 4.9e-6 m; at 500 Hz 2.0e-5)."""
    s = quiet("paper-a", **{"simulation.duration": 3.0})
    errors = {}
    for rate in (1000.0, 500.0):
        tr = closed_loop.simulate(with_sensing(s, state="estimated", rate=rate, **PERFECT))
        gap = tr.extras["belief_position"] - tr.position[:, :2]
        errors[rate] = (float(np.linalg.norm(gap + slid(tr), axis=1).max()), belief_errors(tr)[1])
    assert errors[1000.0][0] < 2e-5 and errors[1000.0][1] < 0.01, errors
    for fine, coarse in zip(errors[1000.0], errors[500.0]):
        assert 2.5 < coarse / fine < 6.0, errors  # second order: 4


def test_odometry_misses_the_integral_of_the_contact_slip():
    """The ball slides on the wet strip of patch-paper-a; odometry (rolling without slip) never
    sees it, so the gap between belief and truth is the integral of the contact point's slip
    velocity v - r (R w) x e3, here 0.144 m: the robot believes it is home and is not. With
    perfect sensors at 1 kHz the two agree within 1 mm (the 100 Hz grid's trapezoid across the
    strip's edges, where the slip starts and stops within a sample, dominates)."""
    s = scenario.load("patch-paper-a")
    tr = closed_loop.simulate(with_sensing(s, state="estimated", rate=1000.0, **PERFECT))
    gap = tr.extras["belief_position"][-1] - tr.position[-1, :2]
    moved = slid(tr)[-1]
    assert np.linalg.norm(moved) > 0.1  # it slid more than 10 cm
    assert np.linalg.norm(gap + moved) < 1e-3, (gap, moved)
    assert np.linalg.norm(tr.extras["belief_position"][-1]) < 1e-3  # it believes it is home


@pytest.mark.parametrize("keys, words", [
    ({"rate": -5.0}, "sensing.rate"),
    ({"fix_rate": 500.0, "rate": 200.0}, "above sensing.rate"),
    ({"imu_mount": (0.5, 0.0, 0.0)}, "outside the shell"),
    ({"rate": 300.0}, "whole number of physics steps"),
    ({"fix_dropout": 1.0}, "below 1"),
    ({"fix_gaps": ((5.0, 2.0),)}, "must end after"),
    ({"state": "estimate"}, "sensing.state"),
])
def test_bad_sensing_is_one_line(keys, words):
    s = quiet("paper-a")
    with pytest.raises(ScenarioError, match=words) as info:
        dataclasses.replace(s, sensing=Sensing(**keys))
    assert "\n" not in str(info.value)


def test_estimated_state_refuses_the_controllers_own_noise():
    s = quiet("paper-a", **{"controller.noise_attitude": 0.01})
    with pytest.raises(ScenarioError, match="controller.noise_attitude"):
        dataclasses.replace(s, sensing=Sensing(state="estimated"))
    # the batched engine runs it, compiled or on each robot's Python estimator, alike:
    from spherebot_mj.sim import engine

    e = with_sensing(quiet("paper-a", **{"simulation.duration": 0.3}), state="estimated")
    fast, slow = (engine.simulate_batch([e], use_compiled=c, record=True) for c in (None, False))
    assert np.array_equal(fast.qpos, slow.qpos) and np.array_equal(fast.belief, slow.belief)


def test_encoders_read_the_wheels_to_their_resolution():
    """A wheel turning at W reads 2 pi dN / (cpr dt): a whole number of counts over the interval,
    within one count (1.23 rad/s at 1024 counts and 200 Hz) of W; a run through encoders of 4096
    counts stays within a centimetre of the run on the exact speeds."""
    from spherebot_mj.sim import sensed

    class D:
        def __init__(self, angle, speed):
            self.qpos = np.array([0, 0, 0, 1, 0, 0, 0, angle, 0.0, 0.0])
            self.qvel = np.array([0, 0, 0, 0, 0, 0, speed, 0.0, 0.0])

    enc = sensed.Encoders(1024, 3, 0.005)
    W = 40.0
    first = enc.speeds(D(1.0, W))
    second = enc.speeds(D(1.0 + W * 0.005, W))
    assert first == [0.0, 0.0, 0.0]
    step = 2 * np.pi / (1024 * 0.005)  # rad/s per count in one interval
    assert abs(second[0] - W) < step and abs(second[0] / step - round(second[0] / step)) < 1e-9
    assert sensed.Encoders(0, 3, 0.005).speeds(D(1.0, W)) == [W, 0.0, 0.0]
    with pytest.raises(ScenarioError, match="without wheels"):
        dataclasses.replace(quiet("paper-a"), sensing=Sensing(state="estimated", encoder_cpr=1024))
    s = quiet("wheels-los-a", **{"simulation.duration": 2.0})
    exact = closed_loop.simulate(with_sensing(s, state="estimated", **PERFECT))
    counted = closed_loop.simulate(with_sensing(s, state="estimated", encoder_cpr=4096, **PERFECT))
    differ = np.abs(exact.position - counted.position).max()
    assert len(exact) == len(counted) == 201 and 0 < differ < 0.01, differ
    from spherebot_mj.checks.metrics import summarize

    # the motors' work is tallied on the estimate's callback too: the energy balance closes
    assert summarize(counted)["wheels"]["checks"]["energy"]["holds"]


def test_a_sweep_of_an_estimated_base_is_read():
    from spherebot_mj import sweeps as sweep

    spec = sweep.spec.from_dict({"name": "s", "base": "imu-los-a", "grid": {"contact.friction": [1.0]}},
                                source="s")
    assert spec.scenario(0).sensing.estimated  # (runs and rows: tests/sweeps/test_belief.py)
