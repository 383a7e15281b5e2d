"""actuation/motors.py: what the motors did, against the DC motor's closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from spherebot_mj.actuation import motors


def test_the_supply_delivers_the_motor_model_s_electrical_energy_closed_form():
    """The DC motor behind MuJoCo's affine actuator (q = T_s (v - W / W0)) has R / k^2 = W0 / T_s:
    held at stall a motor draws T_s W0 (0.5 N m x 600 rad/s = 300 W), all of it copper loss; a
    constant torque q spinning up a rotor of inertia I from rest draws, over a time T,
    q^2 T^2 / (2 I) (the work) + q^2 W0 / T_s T (the windings). A braking motor returns power:
    a shared supply counts it, a motor's own does not."""
    ts, w0, inertia, q0, T = 0.5, 600.0, 0.005, 0.2, 2.0
    assert motors.copper(ts, w0) == 1200.0
    t = np.linspace(0.0, T, 200001)
    W = np.stack([q0 * t / inertia, np.zeros_like(t), -q0 * t / inertia], axis=1)  # two spin up, one holds
    q = np.stack([np.full_like(t, q0), np.full_like(t, ts), np.full_like(t, -q0)], axis=1)
    out = motors.summary(t, W, q, ts, w0)
    spin_up = q0 * q0 * T * T / (2 * inertia) + q0 * q0 * w0 / ts * T
    stall = ts * w0 * T  # 300 W for 2 s
    assert out["electrical_energy"] == pytest.approx(2 * spin_up + stall, rel=1e-4)
    assert out["copper_loss"] == pytest.approx((2 * q0 * q0 + ts * ts) * w0 / ts * T, rel=1e-4)
    assert out["mechanical_work"] == pytest.approx(q0 * q0 * T * T / inertia, rel=1e-4)
    peak = 2 * (q0 * q0 * T / inertia + q0 * q0 * w0 / ts) + ts * w0
    assert out["peak_electrical_power"] == pytest.approx(peak, rel=1e-9)
    # a third motor braking its wheel at -400 rad/s with 0.05 N m: -20 W of work, 3 W of copper loss
    assert motors.electrical_power(np.array(0.05), np.array(-400.0), ts, w0) == pytest.approx(-17.0)
    W[:, 2], q[:, 2] = -400.0, 0.05
    brake = motors.summary(t, W, q, ts, w0)
    assert brake["electrical_energy"] == pytest.approx(spin_up + stall, rel=1e-4)  # its own supply: nothing
    assert brake["electrical_energy_shared_bus"] == pytest.approx(spin_up + stall - 17.0 * T, rel=1e-4)
    assert motors.copper(math.inf, math.inf) == 0.0 and motors.copper(0.5, math.inf) is None


def test_a_motor_is_at_its_limit_on_its_curve_either_way():
    """tau_s (1 - W / W0) speeding up, tau_s braking (the current limit): at 300 of 600 rad/s a
    0.5 N m motor gives at most 0.25 N m forward and 0.5 N m back; within 1e-3 of that it is at
    the limit, and an unlimited motor never is."""
    W = np.full(6, 300.0)
    q = np.array([0.25, 0.2499, 0.2, -0.5, -0.4999, -0.3])
    assert motors.at_limit(q, W, 0.5, 600.0).tolist() == [True, True, False, True, True, False]
    assert not motors.at_limit(q, W, math.inf, math.inf).any()
    assert motors.at_limit(np.array([0.5]), np.array([-300.0]), 0.5, 600.0).tolist() == [True]  # braking


def test_the_tail_is_the_last_quarter_and_at_least_the_last_sample():
    assert motors.tail(100) == 75 and motors.tail(1) == 0 and motors.tail(2) == 1
