"""The line-of-sight law: its design rate, and convergence of position, line of sight and spin
on robots and starts that are not in the repository, in the rolling model and in MuJoCo."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spherebot_mj import scenario, so3
from spherebot_mj.checks import metrics
from spherebot_mj.control.los import los_law
from spherebot_mj.sim import engine, ideal

from ..conftest import quiet


def _random_scenarios(n, seed):
    """Other radii, inertias, masses, frictions, attitudes, starts, initial spins and spin rates."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        r = float(rng.uniform(0.2, 0.6))
        J = np.sort(rng.uniform(0.5, 1.0, 3)) * 0.5 * r * r  # a ball-like body of this size
        bound = J.sum() / (2 * r * r)
        out.append(quiet("los-a", **{
            "robot.radius": r, "robot.inertia": J.tolist(),
            "robot.mass": float(bound * rng.uniform(1.1, 3.0)),
            "contact.friction": float(rng.uniform(0.8, 1.5)),
            "initial.rotation": Rotation.random(random_state=rng).as_matrix().tolist(),
            "initial.position": rng.uniform(-5, 5, 2).tolist(),
            "initial.angular_velocity": rng.normal(0, 1, 3).tolist(),
            "controller.s": float(rng.choice([0.7, 1.0, 1.5, -1.0])),
        }))
    return out


def _ends_converged(tr):
    """The must-show of the issue at 60 s: tilt < 0.5 deg, position < 1 cm, spin < 0.01 rad/s."""
    return (metrics.los_tilt_deg(tr)[-1], metrics.position_error(tr)[-1], metrics.spin_error(tr)[-1])


@pytest.mark.parametrize("model", ["rolling", "paper"])
def test_random_robots_and_starts_converge_in_the_idealized_models(model):
    for s in _random_scenarios(4, seed=11):
        tilt, pos, spin = _ends_converged(ideal.simulate(s, model))
        assert tilt < 0.5 and pos < 0.01 and spin < 0.01, (s.name, model, tilt, pos, spin)


def test_random_robots_and_starts_converge_in_mujoco():
    scenarios = _random_scenarios(4, seed=11)
    res = engine.simulate_batch(scenarios)
    assert res.diverged == [None] * 4
    for j, s in enumerate(scenarios):
        tilt, pos, spin = res.los_tilt_deg[j, -1], res.position_error[j, -1], res.spin_error[j, -1]
        assert tilt < 0.5 and pos < 0.01 and spin < 0.01, (s.name, tilt, pos, spin)


@pytest.mark.parametrize("sigma", [0.4, 0.8])
def test_near_the_goal_the_error_decays_at_the_designed_rate_sigma(sigma):
    """Linearized, the outer loop has a double pole at -sigma: |P| + |A| ~ t e^{-sigma t}.
    Started close, the fitted decay of log(|P| + |A|) / t over a late window is sigma within
    the t-factor's share (d/dt log t = 1/t: 0.05 at t = 20 s)."""
    s = quiet("los-a", **{"controller.sigma": sigma, "initial.position": [0.04, -0.03],
                          "initial.rotation": so3.expm([0.02, 0.01, 0.0]).tolist(),
                          "initial.angular_velocity": [0.0, 0.0, 1.0], "simulation.duration": 40.0})
    tr = ideal.simulate(s, "rolling")
    P = metrics.position_error(tr) / s.robot.radius
    A = np.linalg.norm(tr.rotation[:, :2, 2], axis=1)
    window = (tr.t >= 15) & (tr.t <= 25)
    rate = -np.polyfit(tr.t[window], np.log(P + A)[window], 1)[0]
    assert abs(rate - sigma) < 0.06, rate


def test_direction_and_spin_sense_are_parameters():
    s = quiet("los-b", **{"controller.direction": -1.0, "controller.s": -1.2})
    tr = ideal.simulate(s, "rolling")
    assert s.los_direction == "down" and s.spin_rate == -1.2
    assert metrics.los_tilt_deg(tr)[-1] > 179.5  # Z_b ends pointing down ...
    assert metrics.spin_error(tr)[-1] < 1e-3  # ... spinning about the vertical at -1.2 rad/s
    np.testing.assert_allclose(tr.angular_velocity[-1], [0, 0, 1.2], atol=1e-3)  # w = s b, b = -e3


def test_at_the_goal_the_law_holds_the_spin_with_no_torque():
    """At x = y = 0, Z_b up and w = s e3 the commanded torque is the gyroscopic w x J w only
    (zero for a spin about a principal axis)."""
    R = tuple(np.eye(3).ravel())
    tau = los_law(0.0, 0.0, R, (0.0, 0.0, 1.3), 0.4, 4.0, 0.3, 0.4, 0.5, s=1.3)
    np.testing.assert_allclose(tau, [0.0, 0.0, 0.0], atol=1e-15)


def test_the_los_scenarios_settle_within_a_minute():
    for name in ("los-a", "los-b"):
        s = scenario.load(name)
        tr = ideal.simulate(s, "rolling")
        tilt = metrics.los_tilt_deg(tr)
        assert tilt[tr.t >= 45].max() < 1.0 and metrics.position_error(tr)[tr.t >= 45].max() < 0.01
