"""sim/ideal_rhs.py: the idealized models' right-hand sides against the power balance, an
independent Newton-Euler oracle, and the paper's model as the rolling one without mass."""

import numpy as np

from spherebot_mj import scenario, so3
from spherebot_mj.control.gains import Gains
from spherebot_mj.sim import ideal_rhs

rng = np.random.default_rng(3)
S = scenario.load("paper-a").replace(**{"initial.angular_velocity": [0.8, -1.3, 2.1]})


def test_rolling_power_balance_dT_dt_equals_tau_dot_w():
    """Pointwise, from the right-hand side: d/dt 1/2 w^T M(n) w = tau . w."""
    rhs = ideal_rhs.rhs_factory(S, "rolling")
    J, m, r = np.array(S.robot.inertia), S.robot.mass, S.robot.radius
    g = Gains.from_scenario(S)
    from spherebot_mj.control.gains import torque

    for _ in range(100):
        R = so3.expm(rng.normal(size=3))
        w, p = rng.normal(size=3), rng.uniform(-3, 3, 2)
        f = rhs(0.0, np.concatenate([p, R.ravel(), w]))
        n, n_dot, w_dot = R[2], f[8:11], f[11:14]
        M = np.diag(J) + m * r * r * (np.eye(3) - np.outer(n, n))
        M_dot = -m * r * r * (np.outer(n_dot, n) + np.outer(n, n_dot))
        dT = w @ M @ w_dot + 0.5 * w @ M_dot @ w
        tau = torque(p, R, w, g)
        assert abs(dT - tau @ w) < 1e-11 * (1 + abs(tau @ w))


def newton_euler_oracle(R, w, tau, J, m, r, g):
    """Solve the 6 unknowns (w', F_horizontal) of the rolling ball directly, in world frame.

    m a = F,   a = r (R w') x e3 (rolling, w' in body frame),
    J w' + w x J w = tau + R^T ((-r e3) x F).
    """
    e3 = np.array([0.0, 0.0, 1.0])
    A = np.zeros((6, 6))
    b = np.zeros(6)
    # rows 0-2: J w' - R^T (-r e3 x F) = tau - w x J w
    A[0:3, 0:3] = np.diag(J)
    A[0:3, 3:6] = -R.T @ so3.hat(-r * e3)
    b[0:3] = tau - np.cross(w, J * w)
    # rows 3-5: F - m r (R w') x e3 = 0   ->  F + m r hat(e3) R w' = 0
    A[3:6, 0:3] = m * r * so3.hat(e3) @ R
    A[3:6, 3:6] = np.eye(3)
    sol = np.linalg.solve(A, b)
    return sol[0:3], np.linalg.norm(sol[3:6]) / (m * g)


def test_rolling_dynamics_and_mu_required_match_newton_euler():
    J, m, r, g = np.array(S.robot.inertia), S.robot.mass, S.robot.radius, 9.81
    for _ in range(100):
        R = so3.expm(rng.normal(size=(1, 3)))
        w, tau = rng.normal(size=(1, 3)), rng.normal(size=(1, 3))
        got = ideal_rhs.angular_acceleration(R, w, tau, J, m * r * r)[0]
        want, mu_req = newton_euler_oracle(R[0], w[0], tau[0], J, m, r, g)
        np.testing.assert_allclose(got, want, rtol=1e-11, atol=1e-12)
        spatial = R[0] @ got
        np.testing.assert_allclose(r * np.hypot(spatial[0], spatial[1]) / g, mu_req, rtol=1e-10)


def test_zero_mass_rolling_model_is_the_paper_model():
    R = so3.expm(rng.normal(size=(20, 3)))
    w, tau = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    J = np.array(S.robot.inertia)
    np.testing.assert_allclose(
        ideal_rhs.angular_acceleration(R, w, tau, J, 0.0), (tau - np.cross(w, J * w)) / J, rtol=1e-14
    )
