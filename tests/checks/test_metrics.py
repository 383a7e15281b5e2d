"""Metrics on constructed trajectories whose answers are known."""

import numpy as np
import pytest

from spherebot_mj import scenario, so3
from spherebot_mj.checks import metrics
from spherebot_mj.sim.trajectory import Trajectory


def constructed(pos_xy, R, w, name="paper-a"):
    s = scenario.load(name)
    n = len(pos_xy)
    t = np.arange(n) * 0.01
    position = np.column_stack([pos_xy, np.full(n, 0.4)])
    return Trajectory(t=t, position=position, rotation=R, angular_velocity=w,
                      torque=np.zeros((n, 3)), model="paper", scenario=s)


def test_errors_of_a_known_state():
    R = np.repeat(so3.expm([0.0, np.radians(30), 0.0])[None], 3, axis=0)  # tilted 30 deg
    w = np.repeat((R[0].T @ [0, 0, 1.0])[None], 3, axis=0)  # spinning about the vertical at 1
    tr = constructed(np.array([[3.0, 4.0], [0.3, 0.4], [0.0, 0.0]]), R, w)
    np.testing.assert_allclose(metrics.position_error(tr), [5.0, 0.5, 0.0])
    np.testing.assert_allclose(metrics.los_tilt_deg(tr), 30.0)
    np.testing.assert_allclose(metrics.spin_error(tr), 0.0, atol=1e-15)
    f = metrics.final_state(tr)
    assert f["position_error"] == 0.0 and f["los_tilt_deg"] == pytest.approx(30.0)


def test_settling_time():
    n = 100
    xy = np.column_stack([np.linspace(1.0, 0.0, n) ** 3, np.zeros(n)])
    R = np.repeat(np.eye(3)[None], n, axis=0)
    w = np.repeat([[0, 0, 1.0]], n, axis=0)
    tr = constructed(xy, R, w)
    inside = metrics.position_error(tr) <= 0.01
    first = np.argmax(inside)
    assert metrics.settling_time(tr) == pytest.approx(tr.t[first])
    xy2 = xy.copy()
    xy2[-1] = [1.0, 0.0]  # leaves at the end: never settled
    assert metrics.settling_time(constructed(xy2, R, w)) is None


def test_lyapunov_summary_detects_an_increase():
    assert metrics.lyapunov_summary(np.array([3.0, 2.0, 1.0]))["non_increasing"]
    s = metrics.lyapunov_summary(np.array([3.0, 2.0, 2.5, 1.0]))
    assert not s["non_increasing"] and s["max_increase"] == 0.5


def test_slip_is_judged_over_the_whole_run_where_the_torque_switches_on():
    """mu_required peaks at t = 0: a run at 0.9 mu_min slips 5 mm/s at t = 0.01 s and was
    reported slip-free (slip was ignored before 0.1 s); at 1.1 mu_min it is truly slip-free."""
    from spherebot_mj.sim import closed_loop, ideal

    s = scenario.load("los-a").replace(**{"simulation.duration": 1.0})
    mu_min = float(ideal.simulate(s, "rolling").extras["mu_required"].max())
    assert s.checks.settle_time == 0.0
    verdict = {}
    for factor in (0.9, 1.1):
        tr = closed_loop.simulate(s.replace(**{"contact.friction": factor * mu_min}))
        c = metrics.summarize(tr)["contact"]
        verdict[factor] = c["max_slip_speed_after_settle"] <= s.checks.slip_tolerance
    assert verdict == {0.9: False, 1.1: True}


def test_contact_lost_for_a_sample_is_not_flight():
    t = np.arange(100) * 0.01
    gaps = np.zeros(100, bool)
    gaps[[10, 11, 40]] = True  # soft-contact let-go while sliding: 20 ms at most
    assert metrics.contact_loss(t, gaps, 0.02) == (pytest.approx(0.02), False)
    gaps[50:62] = True  # 120 ms without contact: more than 5 time constants of 20 ms
    longest, airborne = metrics.contact_loss(t, gaps, 0.02)
    assert longest == pytest.approx(0.12) and airborne
    assert metrics.contact_loss(t, np.zeros(100, bool), 0.02) == (0.0, False)
