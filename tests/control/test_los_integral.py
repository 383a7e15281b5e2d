"""The line-of-sight law with integral action (control/los_integral.py): its outer loop has the
triple pole it claims; on a level floor it meets position, spin and line of sight like ``los``;
on a 5 degree slope it does not believe it holds the target within 1 mm after 60 s in MuJoCo,
from both paper starts (issue 26), where ``los`` misses by 0.15 m; the rolling model agrees."""

import numpy as np
import pytest

import spherebot_mj as sb
from spherebot_mj.checks import claims, metrics
from spherebot_mj.control.los_integral import los_integral, outer_gains


@pytest.mark.parametrize("s, sigma", [(1.0, 0.5), (-1.0, 0.5), (2.0, 1.3), (0.3, 0.2)])
def test_the_outer_loop_has_a_triple_pole_at_minus_sigma(s, sigma):
    """P' = U, A' = U + i s A, I' = P with U = -k0 I - k1 P - k2 A: the closed loop's matrix on
    (P, A, I) has the eigenvalue -sigma three times (its characteristic polynomial (l + sigma)^3)."""
    k0, k1, k2 = outer_gains(s, sigma)
    u = np.array([-k1, -k2, -k0])  # U as a row on (P, A, I)
    M = np.array([u, u + np.array([0, 1j * s, 0]), [1, 0, 0]])
    np.testing.assert_allclose(np.poly(M), np.poly([-sigma] * 3), atol=1e-12)


def test_the_law_uses_the_gains_it_derives():
    """At rest (w = 0, Z_b up) the commanded U is -k0 I - k1 P (A = 0), read back from the torque:
    tau = M (w_d' + kw w_d), here with w_d' ~ 0 to first order; checked on a small error, where the
    bound on U and the integrand's weights are 1 to first order."""
    s, sigma, kw, r = 1.0, 0.5, 8.0, 0.4
    k0, k1, _ = outer_gains(s, sigma)
    P, integral = 1e-4 * (1 + 2j), 1e-4 * (-3 + 1j)
    R = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
    out = los_integral(P.real * r, P.imag * r, R, (0.0, 0.0, 0.0), (integral.real * r, integral.imag * r),
                       r, 0.0, 1.0, 1.0, 1.0, s, sigma, kw)
    U = -k0 * integral - k1 * P
    # J = 1, mass 0: tau = w_d' + kw w_d with w_d = (-Im U, Re U, s) and w_d' = R^T Omega_d' (U' = -k0 P)
    dU = -k0 * P
    np.testing.assert_allclose(out[:2], [-dU.imag + kw * -U.imag, dU.real + kw * U.real], rtol=1e-6)
    np.testing.assert_allclose(out[3:], [P.real * r, P.imag * r], rtol=1e-6)  # I' = P (m s)


def tail_max(tr):
    err = metrics.position_error(tr)
    return float(err[tr.t >= claims.tail_start(tr) - 1e-12].max())


def test_on_level_ground_it_meets_what_los_meets():
    s = sb.load_scenario("los-a", **{"controller.law": "los-integral"})
    for model in ("rolling", "mujoco"):
        verdict = {c.claim: c.holds for c in claims.check_all(sb.simulate(s, model=model))}
        assert verdict["position"] and verdict["spin"] and verdict["line_of_sight"], (model, verdict)


@pytest.mark.parametrize("start", ["a", "b"])
def test_on_a_slope_it_does_not_believe_it_holds_the_target_within_1_mm(start):
    """The requirement: 5 degrees, the law believing level ground, from the paper's start, in
    MuJoCo, within 1 mm over the last 6 s of 60 (measured 0.82 mm from a, 0.85 mm from b: a steady
    orbit at the spin rate, from gravity's moment through the unequal inertias J1 != J2, which no
    integral of the position removes). The rolling model agrees within 0.1 mm over that tail
    (measured 1.6e-5 and 2.0e-5 m)."""
    s = sb.load_scenario(f"slope-los-integral-{start}")
    mj = sb.simulate(s, model="mujoco")
    position = next(c for c in claims.check_all(mj) if c.claim == "position")
    assert s.checks.position_tolerance == 0.001 and position.holds, position.value
    assert mj.extras["law_state"].shape == (len(mj), 2)
    rolling = sb.simulate(s, model="rolling")
    tail = mj.t >= claims.tail_start(mj) - 1e-12
    assert np.abs(mj.position[tail, :2] - rolling.position[tail, :2]).max() < 1e-4
    assert tail_max(rolling) < 1e-3
    # what the integral holds: the same state in both models, within 1 %
    np.testing.assert_allclose(mj.extras["law_state"][-1], rolling.extras["law_state"][-1], rtol=1e-2)


def test_without_integral_action_the_line_of_sight_law_misses_by_15_cm():
    """The same slope, the same start: ``los`` settles where its position feedback meets the slope
    (0.149 m in the rolling model), more than a hundred times the integral law's miss."""
    s = sb.load_scenario("slope-los-integral-a")
    plain = sb.simulate(s.replace(**{"controller.law": "los"}), model="rolling")
    assert 0.1 < tail_max(plain) < 0.2
    assert tail_max(sb.simulate(s, model="rolling")) < tail_max(plain) / 100
