"""The idealized models: conservation laws, an independent Newton-Euler oracle, integration."""

import numpy as np
from scipy.integrate import solve_ivp

from spherebot_mj import scenario, so3
from spherebot_mj.control.gains import Gains
from spherebot_mj.sim import ideal, ideal_rhs

from .. import laws

rng = np.random.default_rng(2)
S = scenario.load("paper-a").replace(**{"initial.angular_velocity": [0.8, -1.3, 2.1]})


def zero(*_args):
    return 0.0, 0.0, 0.0


ZERO = laws.spec("zero")


def kinetic_energy(tr, mass):
    J = np.array(tr.scenario.robot.inertia)
    w, n = tr.angular_velocity, tr.rotation[:, 2, :]
    r = tr.scenario.robot.radius
    wn = np.sum(w * n, axis=1)
    return 0.5 * np.sum(J * w * w, axis=1) + 0.5 * mass * r * r * (np.sum(w * w, axis=1) - wn**2)


def test_torque_free_paper_model_conserves_energy_and_momentum_magnitude():
    tr = ideal.simulate(S.replace(**{"simulation.duration": 20.0, "controller.law": ZERO}), "paper")
    J = np.array(S.robot.inertia)
    T = kinetic_energy(tr, 0.0)
    L = np.linalg.norm(J * tr.angular_velocity, axis=1)
    # Tolerance: rtol = 1e-10 per step, accumulated over ~1500 steps.
    assert np.abs(T - T[0]).max() < 1e-7 * T[0]
    assert np.abs(L - L[0]).max() < 1e-7 * L[0]
    assert np.abs(tr.torque).max() == 0.0


def test_torque_free_rolling_model_conserves_rolling_kinetic_energy():
    tr = ideal.simulate(S.replace(**{"simulation.duration": 20.0, "controller.law": ZERO}), "rolling")
    T = kinetic_energy(tr, S.robot.mass)
    assert np.abs(T - T[0]).max() < 1e-7 * T[0]
    # It genuinely rolls: the centre moves.
    assert np.linalg.norm(tr.position[-1, :2] - tr.position[0, :2]) > 0.1


def test_integration_matches_an_independent_quaternion_integration():
    """Re-integrate the rolling closed loop on (x, y, q, w) with LSODA; compare on the grid."""
    s = scenario.load("paper-b").replace(**{"simulation.duration": 15.0})
    tr = ideal.simulate(s, "rolling")
    g = Gains.from_scenario(s)
    J, mr2 = np.array(s.robot.inertia), s.robot.mass * s.robot.radius**2
    from spherebot_mj.control.gains import torque

    def f(_t, y):
        q = y[2:6] / np.linalg.norm(y[2:6])
        R = so3.quat_to_matrix(q)
        w = y[6:9]
        tau = torque(y[:2], R, w, g)
        wd = ideal_rhs.angular_acceleration(R[None], w[None], tau[None], J, mr2)[0]
        qd = 0.5 * so3.quat_multiply(q, np.concatenate([[0.0], w]))
        r = s.robot.radius
        return np.concatenate([[r * w @ R[1], -r * w @ R[0]], qd, wd])

    q0 = so3.quat_from_matrix(np.array(s.initial.rotation))
    y0 = np.concatenate([s.initial.position, q0, s.initial.angular_velocity])
    ref = solve_ivp(f, (0, 15.0), y0, method="LSODA", t_eval=tr.t, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(tr.position[:, :2], ref.y[0:2].T, atol=1e-6)
    np.testing.assert_allclose(tr.angular_velocity, ref.y[6:9].T, atol=1e-6)
    np.testing.assert_allclose(tr.rotation, so3.quat_to_matrix(ref.y[2:6].T), atol=1e-6)


def test_orthogonality_drift_is_reported_and_small():
    tr = ideal.simulate(scenario.load("paper-a"), "rolling")
    assert 0 < tr.info["orthogonality_drift"] < 1e-7
    assert so3.orthogonality_error(tr.rotation).max() < 1e-14  # stored R re-orthonormalized
    assert tr.t[1] - tr.t[0] == 0.01 and len(tr.t) == 4001


def test_mu_required_is_the_centres_horizontal_acceleration_over_g():
    """Against an independent estimate: the centre's acceleration by central differences of
    the recorded positions (100 Hz; error h^2 times the fourth derivative / 12, below 1e-4
    here), |a_xy| / g. Both assume rolling without slip; the friction needed is the
    horizontal force over m g."""
    s = scenario.load("paper-a")
    tr = ideal.simulate(s, "rolling")
    h = tr.t[1] - tr.t[0]
    a = (tr.position[2:, :2] - 2 * tr.position[1:-1, :2] + tr.position[:-2, :2]) / h**2
    fd = np.linalg.norm(a, axis=1) / s.simulation.gravity
    np.testing.assert_allclose(tr.extras["mu_required"][1:-1], fd, atol=2e-3)
    assert tr.extras["mu_required"].max() < s.contact.friction  # rolling is feasible at mu = 1
