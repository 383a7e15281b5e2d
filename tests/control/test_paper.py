"""The controller against the paper's theory and a literal transcription of its equations."""

import numpy as np

from spherebot_mj import scenario, so3
from spherebot_mj.checks import metrics
from spherebot_mj.control.gains import Gains, torque
from spherebot_mj.control.paper import lyapunov, torque_law
from spherebot_mj.sim import ideal, ideal_rhs

rng = np.random.default_rng(1)
S = scenario.load("paper-a")
GAINS = Gains.from_scenario(S)


def random_states(n):
    pos = rng.uniform(-5, 5, size=(n, 2))
    R = so3.expm(rng.normal(size=(n, 3)) * 2.0)
    w = rng.normal(size=(n, 3)) * 2.0
    return pos, R, w


def paper_literal(pos, R, w, g):
    """f_ff and f_pd exactly as printed in the paper, with numpy, as an independent oracle."""
    J = np.diag([g["J1"], g["J2"], g["J3"]])
    Ji = np.linalg.inv(J)
    n = R.T @ np.array([0, 0, 1.0])
    x, y = pos
    e1, e2 = np.eye(3)[0], np.eye(3)[1]
    f_ff = np.cross(n, w) + 0.5 * (np.cross(w, n) + Ji @ (np.cross(w, J @ n) - np.cross(J @ w, n)))
    f_pd = -Ji @ (g["kp"] * g["radius"] * R.T @ (x * e2 - y * e1) + g["kv"] * (w - n))
    return J @ (f_ff + f_pd)


def test_controller_matches_the_papers_equations():
    pos, R, w = random_states(200)
    got = torque(pos, R, w, GAINS)
    want = np.array([paper_literal(p, r, v, GAINS) for p, r, v in zip(pos, R, w)])
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_scalar_and_batched_paths_agree_bitwise():
    pos, R, w = random_states(50)
    batched = torque(pos, R, w, GAINS)
    for i in range(50):
        scalar = torque_law(
            float(pos[i, 0]), float(pos[i, 1]), R[i].ravel().tolist(), w[i].tolist(), *GAINS.values
        )
        np.testing.assert_array_equal(np.array(scalar), batched[i])


def test_dV_dt_equals_minus_kv_e_squared_along_the_paper_model():
    """dV/dt = grad V . f(y) from the package's right-hand side, against -kv |e|^2."""
    rhs = ideal_rhs.rhs_factory(S, "paper")
    J = np.array(S.robot.inertia)
    pos, R, w = random_states(300)
    for p, r, v in zip(pos, R, w):
        y = np.concatenate([p, r.ravel(), v])
        f = rhs(0.0, y)
        n, n_dot, w_dot = r[2], f[8:11], f[11:14]
        e = v - n
        dV = S.controller.kp * (p[0] * f[0] + p[1] * f[1]) + (J * e) @ (w_dot - n_dot)
        assert abs(dV + S.controller.kv * e @ e) <= 1e-12 * (1 + e @ e + np.abs(f).max())


def test_V_non_increasing_along_a_paper_model_run():
    tr = ideal.simulate(S, "paper")
    V = metrics.lyapunov_function(tr)
    assert V[0] > 60  # kp/2 |(4, 3)|^2 + 1/2 e^T J e
    assert np.diff(V).max() <= 1e-8 * V[0]
    assert V[-1] < 1e-9 * V[0]


def test_target_set_is_invariant():
    """x = y = 0 and w = R^T e3: the robot stays put, spinning about the vertical."""
    for model in ("paper", "rolling"):
        for R0 in so3.expm(rng.normal(size=(3, 3))):
            s = S.replace(**{
                "initial.position": [0.0, 0.0],
                "initial.rotation": R0.tolist(),
                "initial.angular_velocity": R0[2].tolist(),
                "simulation.duration": 10.0,
            })
            tr = ideal.simulate(s, model)
            assert metrics.position_error(tr).max() < 1e-8
            assert metrics.spin_error(tr).max() < 1e-8
            np.testing.assert_allclose(tr.angular_velocity[-1], R0[2], atol=1e-8)


def test_lyapunov_formula():
    R = np.eye(3)
    V = lyapunov([1.0, 2.0], R, [0, 0, 1.0], GAINS)  # e = 0
    np.testing.assert_allclose(V, 0.5 * 5.0 * 5.0)
    V = lyapunov([0.0, 0.0], R, [1.0, 0, 1.0], GAINS)  # e = e1
    np.testing.assert_allclose(V, 0.5 * 0.3)


def test_torque_limits_saturate():
    g = Gains(law=GAINS.law, values=GAINS.values, torque_limit=(0.1, 0.2, 0.3))
    pos, R, w = random_states(100)
    tau = torque(pos, R, w, g)
    assert np.all(np.abs(tau) <= np.array([0.1, 0.2, 0.3]))
