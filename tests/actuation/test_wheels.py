"""Reaction wheels: the physics keeps its invariants in every model, the models agree, the
drive realizes the law's torque exactly until a limit, and bad wheels are one line."""

import math
import warnings

import numpy as np
import pytest

from spherebot_mj import scenario
from spherebot_mj.actuation import motors, wheels
from spherebot_mj.checks import wheels as wheel_checks
from spherebot_mj.errors import ScenarioError, SpherebotWarning
from spherebot_mj.sim import closed_loop, engine, ideal

from .. import laws

INF = math.inf


def wheeled(name="paper-a", **changes):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        return scenario.load(name).replace(**{"actuators.kind": "wheels", **changes})


def free_gyrostat(**changes):
    """Motors off (a zero law, no compensation), a tumbling, rolling start, wheels spinning."""
    return wheeled(**{"controller.law": laws.spec("zero"), "wheels.gyroscopic_compensation": False,
                      "initial.angular_velocity": [0.5, -0.3, 0.8],
                      "initial.wheel_speeds": [50.0, -80.0, 60.0], "simulation.duration": 20.0, **changes})


def invariants(tr):
    """(|R M(t) - R M(0)|, | |M| - |M(0)| |, |M.n - M(0).n| (N m s), |T - T(0)| / T(0)), max over the run."""
    s = tr.scenario
    mass = 0.0 if tr.model == "paper" else s.robot.mass
    if tr.model == "mujoco":
        v, z = tr.extras["linear_velocity"], tr.position[:, 2]
    else:
        v, z = wheels.rolling_velocity(tr.rotation, tr.angular_velocity, s.robot.radius), s.robot.radius
    M = wheels.contact_momentum(tr.rotation, tr.angular_velocity, tr.wheel_speed, v, z, s, mass)
    T = wheels.kinetic_energy(tr.angular_velocity, tr.wheel_speed, v, s, mass)
    norm = np.linalg.norm(M, axis=1)
    return (np.linalg.norm(M - M[0], axis=1).max(), np.abs(norm - norm[0]).max(),
            np.abs(M[:, 2] - M[0, 2]).max(), np.abs(T - T[0]).max() / T[0])


@pytest.mark.parametrize("model", ["rolling", "paper"])
def test_the_free_gyrostat_keeps_energy_and_momentum_in_the_idealized_models(model):
    """With the motors off each wheel's momentum is constant, and so are the energy and the world
    vector of the momentum about the contact point: to 1e-8 (the integration tolerance 1e-10
    accumulated over 20 s)."""
    tr = ideal.simulate(free_gyrostat(), model)
    dM, dnorm, dMn, dT = invariants(tr)
    assert dM < 1e-8 and dnorm < 1e-8 and dMn < 1e-8 and dT < 1e-8, (dM, dnorm, dMn, dT)
    h = wheels.wheel_momenta(tr.angular_velocity, tr.wheel_speed, tr.scenario)
    assert np.abs(h - h[0]).max() < 1e-8  # each wheel's own momentum, with no motor torque
    assert np.abs(tr.motor_torque).max() == 0.0


def test_bearing_friction_is_internal_it_spends_energy_and_keeps_the_momentum():
    """Motors off, bearings of 0.002 N m s: the friction torques are internal, so the momentum
    about the contact point stays constant (1e-8), while the energy falls by exactly the
    friction's work int b sum W^2 dt (the energy check, to its quadrature), by far more than
    that check's tolerance; each wheel slows towards the shell's spin."""
    tr = ideal.simulate(free_gyrostat(**{"wheels.friction": 0.002}), "rolling")
    dM, dnorm, dMn, dT = invariants(tr)
    assert dM < 1e-8 and dMn < 1e-8, (dM, dMn)
    energy = wheel_checks.assess(tr)["checks"]["energy"]
    assert energy["holds"], energy
    v = wheels.rolling_velocity(tr.rotation, tr.angular_velocity, tr.scenario.robot.radius)
    T = wheels.kinetic_energy(tr.angular_velocity, tr.wheel_speed, v, tr.scenario, tr.scenario.robot.mass)
    assert T[0] - T[-1] > 20 * energy["tolerance"]  # the friction's work is seen, not hidden in the tolerance
    assert (np.abs(tr.wheel_speed[-1]) < np.abs(tr.wheel_speed[0])).all()


def test_the_free_gyrostat_keeps_them_in_mujoco_to_its_contact_tolerance_and_agrees_with_rolling():
    """MuJoCo's soft contact (the ball 0.4 mm into the floor, creeping) keeps the momentum to
    1e-3 N m s and the energy to 1e-5 over 20 s (measured 7e-5 and 1.4e-7); it follows the
    rolling model with rotors within 1 cm (measured 3.5 mm)."""
    s = free_gyrostat()
    mj, ro = closed_loop.simulate(s), ideal.simulate(s, "rolling")
    dM, dnorm, dMn, dT = invariants(mj)
    assert dM < 1e-3 and dnorm < 1e-3 and dMn < 1e-3 and dT < 1e-5, (dM, dnorm, dMn, dT)
    assert np.linalg.norm(mj.position[:, :2] - ro.position[:, :2], axis=1).max() < 0.01
    assert np.abs(mj.wheel_speed - ro.wheel_speed).max() < 0.5  # rad/s, of 50-80


def test_the_drive_makes_the_shell_move_as_a_body_torque_robot_until_a_limit():
    """Ideal motors, the compensation on: the shell of the wheeled robot moves as a body-torque
    robot of inertia I_c (the shell with the rotors' axes free) under the same law, to rounding,
    bearing friction and spinning wheels included (the drive pays for both)."""
    s = wheeled("los-a", **{"wheels.max_torque": INF, "wheels.max_speed": INF, "simulation.duration": 10.0,
                            "wheels.friction": 0.01, "initial.wheel_speeds": [100.0, -50.0, 30.0]})
    body = scenario.load("los-a").replace(**{"robot.inertia": list(s.plant_inertia),
                                             "simulation.duration": 10.0})
    a, b = closed_loop.simulate(s), closed_loop.simulate(body)
    assert np.abs(a.position - b.position).max() < 1e-9
    assert np.abs(a.angular_velocity - b.angular_velocity).max() < 1e-9
    assert np.abs(a.torque - b.torque).max() < 1e-8  # what the wheels give the shell: the law's
    r = ideal.simulate(s, "rolling")
    assert np.abs(r.torque - ideal.simulate(body, "rolling").torque).max() < 1e-6
    assert np.abs(r.position - ideal.simulate(body, "rolling").position).max() < 1e-9


def test_real_motors_part_from_the_body_torque_robot_where_they_reach_their_limit():
    """A gentle los (sigma 0.2, kw 1) from near the target, already spinning, asks 0.14 N m: the
    0.2 N m motors give it until their wheels approach 40 rad/s, where back-EMF leaves less
    (measured: the first sample at a limit 1.41 s in). Until then the shell moves as the
    body-torque robot's to rounding; a second later the two are millimetres apart (2.6 mm)."""
    ch = {"simulation.duration": 4.0, "initial.position": [1.0, 0.5], "initial.rotation": np.eye(3).tolist(),
          "initial.angular_velocity": [0.0, 0.0, 1.0], "controller.sigma": 0.2, "controller.kw": 1.0}
    s = wheeled("los-a", **{"wheels.max_torque": 0.2, "wheels.max_speed": 40.0, **ch})
    body = scenario.load("los-a").replace(**{"robot.inertia": list(s.plant_inertia), **ch})
    real, b = closed_loop.simulate(s), closed_loop.simulate(body)
    limited = np.flatnonzero(motors.at_limit(real.motor_torque, real.wheel_speed, 0.2, 40.0).any(axis=1))
    assert limited.size and limited[0] > 50, limited[:3]  # not at the start: the comparison means something
    gap = np.linalg.norm(real.position - b.position, axis=1)
    assert gap[:limited[0]].max() < 1e-9
    assert gap[limited[0] + 100] > 1e-3


def test_the_los_law_brings_a_wheeled_robot_home_and_the_wheels_hold_the_spin():
    """Ideal motors: the ball converges as with body torques, and since the momentum about the
    contact point stays 0, the z wheel ends holding the spin's: h_z = -I_c3 s, W_z = -(I_c3 / I_a + 1) s."""
    s = wheeled("los-a", **{"wheels.max_torque": INF, "wheels.max_speed": INF})
    tr = closed_loop.simulate(s)
    from spherebot_mj.checks import metrics

    assert metrics.position_error(tr)[-1] < 1e-6 and metrics.los_tilt_deg(tr)[-1] < 1e-4
    Ic3 = s.plant_inertia[2]
    expect = -(Ic3 / s.wheels.inertia[0] + 1.0) * s.controller.s
    np.testing.assert_allclose(tr.wheel_speed[-1], [0.0, 0.0, expect], atol=1e-3)


def test_the_motor_curve_bounds_what_the_motors_deliver():
    """Every motor torque recorded lies within its DC curve: |q| <= tau_s, and speeding up no
    more than tau_s (1 - |W| / W0), in MuJoCo (its affine actuator) and the rolling model."""
    s = wheeled("los-a", **{"simulation.duration": 15.0})
    for tr in (closed_loop.simulate(s), ideal.simulate(s, "rolling")):
        q, W = tr.motor_torque, tr.wheel_speed
        assert np.abs(q).max() <= 0.5 + 1e-9
        speeding = q * W > 0
        assert (np.abs(q[speeding]) <= 0.5 * (1 - np.abs(W[speeding]) / 600.0) + 1e-9).all()
        assert motors.at_limit(q, W, 0.5, 600.0).any()  # and they do reach it


def test_four_wheels_on_a_pyramid_and_a_light_robot_converge_and_keep_the_bookkeeping():
    """A robot not in the repo: 5 kg, four 0.15 kg wheels on a pyramid (redundant), another
    start, already turning; the los law with ideal motors brings it home in MuJoCo and the
    rolling model, and the wheels end holding what the momentum bookkeeping says: at rest on
    the target, R h = M(0) - R I_c w (M about the contact point is constant in space)."""
    c, t = math.cos(math.radians(54.7356)), math.sin(math.radians(54.7356))
    axes = [[t, 0, c], [0, t, c], [-t, 0, c], [0, -t, c]]
    s = wheeled("los-b", **{"robot.mass": 5.0, "robot.inertia": [0.35, 0.42, 0.47], "wheels.axes": axes,
                            "wheels.mass": 0.15, "wheels.inertia": [0.004, 0.002], "wheels.max_torque": INF,
                            "wheels.max_speed": INF, "initial.position": [-2.0, 3.5],
                            "initial.angular_velocity": [0.2, 0.0, -0.3]})
    from spherebot_mj.checks import metrics

    r = s.robot.radius
    v0 = wheels.rolling_velocity(np.array(s.initial.rotation), np.array(s.initial.angular_velocity), r)
    h0 = wheels.momentum_vector(np.array(s.initial.angular_velocity), np.zeros(4), s)
    M0 = wheels.contact_momentum(np.array(s.initial.rotation), np.array(s.initial.angular_velocity),
                                 np.zeros(4), v0, r, s, s.robot.mass)
    assert np.linalg.norm(M0) > 0.1 and np.linalg.norm(h0) > 0.001  # not a start at rest
    Ic = wheels.free_inertia(s)
    for tr in (closed_loop.simulate(s), ideal.simulate(s, "rolling")):
        assert metrics.position_error(tr)[-1] < 1e-4 and metrics.los_tilt_deg(tr)[-1] < 0.01
        h = wheels.momentum_vector(tr.angular_velocity[-1], tr.wheel_speed[-1], s)
        R, w = tr.rotation[-1], tr.angular_velocity[-1]
        np.testing.assert_allclose(R @ h, M0 - R @ Ic @ w, atol=2e-3)


def test_the_batched_engine_runs_the_wheels_as_the_single_run_does():
    s = wheeled("los-a", **{"simulation.duration": 3.0})
    t = s.replace(**{"wheels.max_torque": 1.0})
    single = closed_loop.simulate(s)
    res = engine.simulate_batch([s, t], record=True)
    assert np.array_equal(res.qpos[0], single.extras["qpos"])
    assert res.wheels[0]["peak_wheel_speed"] == pytest.approx(float(np.abs(single.wheel_speed).max()))
    held = s.replace(**{"controller.rate": 100.0})
    res = engine.simulate_batch([held], record=True)
    assert np.array_equal(res.qpos[0], closed_loop.simulate(held).extras["qpos"])


@pytest.mark.parametrize("changes, message", [
    ({"wheels.axes": [[1, 0, 0], [0, 1, 0], [1, 1, 0]]}, "do not span all three directions"),
    ({"wheels.axes": [[1, 0, 0], [0, 0, 0], [0, 0, 1]]}, r"wheels.axes\[1\] .*non-zero"),
    ({"wheels.mass": 2.0}, "3 wheels weigh 6 kg, not less than robot.mass = 4 kg"),
    ({"wheels.inertia": [0.1, 0.06]}, "rotors leave the shell the moments"),
    ({"wheels.inertia": [0.01, 0.002]}, "axial inertia exceeds twice the transverse"),
    ({"wheels.max_torque": -0.5}, r"wheels.max_torque = -0.5: must be > 0"),
    ({"wheels.max_speed": 0.0}, r"wheels.max_speed = 0.0: must be > 0"),
    ({"simulation.integrator": "implicitfast"}, "drops the gyroscopic derivatives"),
    ({"initial.wheel_speeds": [1.0, 2.0]}, "2 speeds for 3 wheels"),
    ({"actuators.torque_limit": [1.0, 1.0, 1.0]}, "the motors' limits are wheels.max_torque"),
    ({"wheels.axes": []}, r"wheels.axes = \[\]: give one or more vectors"),
])
def test_bad_wheels_are_one_line(changes, message):
    with pytest.raises(ScenarioError, match=message) as info:
        wheeled(**changes)
    assert "\n" not in str(info.value)


def test_what_wheels_need_and_what_only_warns():
    with pytest.raises(ScenarioError, match="controller.noise_wheel_speed = 1 needs"):
        scenario.load("los-a").replace(**{"controller.noise_wheel_speed": 1.0})
    with pytest.raises(ScenarioError, match=r"'wheel_speeds' in \[wheels\]: it belongs in \[initial\]"):
        scenario.from_dict({"actuators": {"kind": "wheels"}, "wheels": {"wheel_speeds": [1, 2, 3]}})
    with pytest.warns(SpherebotWarning, match="beyond its no-load speed"):
        scenario.from_dict({"actuators": {"kind": "wheels"}, "initial": {"wheel_speeds": [700, 0, 0]}})
    with pytest.warns(SpherebotWarning, match="products of inertia up to 0.0024"):
        scenario.from_dict({"actuators": {"kind": "wheels"},
                            "wheels": {"axes": [[1, 0, 0], [0, 1, 0], [0.6, 0, 0.8]]}})


def test_a_law_believes_the_budget_it_is_given():
    s = wheeled("los-a", **{"controller.law": "los-budget"})
    names = list(s.law.param_names)
    assert s.law_values[5:7] == (0.5, 3.0)  # torque_budget, momentum_budget: the wheels'
    t = s.replace(**{"controller.torque_budget": 0.3, "controller.momentum_budget": 2.0})
    assert t.law_values[5:7] == (0.3, 2.0) and t.law_values[7:] == s.law_values[7:], names




def test_wheels_need_the_wheels_kind():
    with pytest.raises(ScenarioError, match='a \\[wheels\\] table needs \\[actuators\\] kind = "wheels"'):
        scenario.from_dict({"wheels": {"mass": 0.1}})
    with pytest.raises(ScenarioError, match="initial.wheel_speeds needs"):
        scenario.from_dict({"initial": {"wheel_speeds": [1.0, 2.0, 3.0]}})


def test_the_checks_of_a_wheeled_run():
    s = wheeled("los-a", **{"simulation.duration": 10.0})
    tr = ideal.simulate(s, "rolling")
    out = wheel_checks.assess(tr)
    assert set(out["checks"]) == {"within_limits", "momentum", "energy", "saturation"}
    assert all(c["holds"] for k, c in out["checks"].items() if k != "saturation"), out["checks"]
    # the plain los law asks more than the 0.5 N m motors give for the whole 10 s: saturated
    assert out["saturated_fraction"] > 0.5 and not out["checks"]["saturation"]["holds"]
    small = wheel_checks.assess(ideal.simulate(s.replace(**{"wheels.max_speed": 150.0}), "rolling"))
    assert not small["checks"]["within_limits"]["holds"]  # 150 rad/s wheels run into their limit


def test_a_law_can_ask_for_the_wheels_momentum_on_every_path(tmp_path):
    """``wheel_momentum`` right after w: h (body frame, N m s), the same on the compiled and
    Python callbacks, the batched engine and the rolling model (zeros without wheels)."""
    (tmp_path / "bleed.py").write_text(
        "def bleed(x, y, R, w, wheel_momentum, k=0.3):\n"
        "    h1, h2, h3 = wheel_momentum\n"
        "    return -k * w[0] + 0.1 * h1, -k * w[1] + 0.1 * h2, -k * w[2] + 0.1 * h3\n")
    s = wheeled(**{"controller.law": f"{tmp_path / 'bleed.py'}:bleed", "simulation.duration": 3.0,
                   "initial.wheel_speeds": [50.0, 0.0, -30.0]})
    assert s.law.uses_momentum and s.law.param_names == ("k",)
    a = closed_loop.simulate(s)
    assert a.info["controller"]["path"] == "compiled"
    b = closed_loop.simulate(s, use_compiled=False)
    assert np.array_equal(a.extras["qpos"], b.extras["qpos"])
    assert np.array_equal(engine.simulate_batch([s], record=True).qpos[0], a.extras["qpos"])
    r = ideal.simulate(s, "rolling")
    assert np.abs(a.wheel_speed - r.wheel_speed).max() < 0.01
    h = wheels.momentum_vector(a.angular_velocity[0], a.wheel_speed[0], s)
    tau0 = (-0.3 * a.angular_velocity[0] + 0.1 * h)
    np.testing.assert_allclose(a.torque[0], tau0, atol=1e-9)  # what the wheels gave: the law's torque
    (tmp_path / "late.py").write_text("def late(x, y, R, w, k, wheel_momentum):\n    return 0.0, 0.0, 0.0\n")
    with pytest.raises(ScenarioError, match="wheel_momentum must come right after w"):
        wheeled(**{"controller.law": f"{tmp_path / 'late.py'}:late"})


def test_measured_wheel_speeds_are_noisy_the_same_way_on_both_held_paths():
    s = wheeled("los-a", **{"controller.law": "los-budget", "simulation.duration": 2.0,
                            "controller.rate": 100.0, "controller.noise_wheel_speed": 2.0})
    clean = s.replace(**{"controller.noise_wheel_speed": 0.0})
    a, b = closed_loop.simulate(s), closed_loop.simulate(clean)
    assert not np.array_equal(a.extras["qpos"], b.extras["qpos"])
    assert np.array_equal(engine.simulate_batch([s], record=True).qpos[0], a.extras["qpos"])


def test_a_law_asking_far_more_than_the_motors_give_fails_the_saturation_check():
    """(100, -100, 100) N m through 0.5 N m motors: a motor at its limit in every sample, the
    required saturation check fails; the paper's law, at its limits on the way, has left them
    by the last quarter and passes. Their supply peaks at three motors at stall, 3 T_s W0."""
    over = wheeled("los-a", **{"controller.law": laws.spec("overdrive"), "simulation.duration": 3.0})
    out = wheel_checks.assess(closed_loop.simulate(over))
    assert out["saturated_tail_fraction"] == 1.0 and not out["checks"]["saturation"]["holds"]
    assert out["peak_electrical_power"] == pytest.approx(3 * 0.5 * 600.0, rel=1e-9)
    tr = ideal.simulate(scenario.load("wheels-paper-a"), "rolling")
    ok = wheel_checks.assess(tr)
    assert ok["saturated_fraction"] > 0.1 and ok["checks"]["saturation"]["holds"], ok["checks"]["saturation"]


def test_the_energy_balance_is_exact_at_the_physics_rate_for_a_law_that_jumps():
    """A bounded pseudo-random law (tests/laws.py:jitter) changes its torque at every stage of
    every RK4 step, and the bearings lose 0.0003 N m s: the work tallied at every stage closes the
    balance to 1e-5 of the energy turned over (measured 5e-9), while the sample grid's quadrature
    cannot even see the friction: its error estimate, the old check's tolerance, exceeds twice
    the friction's work (what a friction of the wrong sign would leave)."""
    s = wheeled("los-a", **{"controller.law": laws.spec("jitter"), "controller.amp": 0.3,
                            "controller.bias": 0.05, "wheels.friction": 0.0003, "simulation.duration": 5.0})
    tr = closed_loop.simulate(s)
    energy = wheel_checks.assess(tr)["checks"]["energy"]
    assert energy["holds"], energy
    W, q = tr.wheel_speed, tr.motor_torque
    dt = tr.t[1] - tr.t[0]
    friction = 0.0003 * np.sum(W * W) * dt
    assert energy["tolerance"] < 0.01 * friction  # a friction of the wrong sign, or none, fails it
    P = motors.power(q, W) - 0.0003 * np.sum(W * W, axis=1)
    quad = np.sum(np.abs(np.diff(P, 2))) * dt / 12.0
    assert quad > 2 * friction, (quad, friction)


def test_mujoco_keeps_the_momentum_to_its_measured_tolerance_with_the_motors_working():
    """wheels-los-a's first 20 s (the motors at their limit on the way): the momentum about the
    contact point drifts 1.9e-4 N m s, within the check's 2.1e-3 (7e-4 of I_a W0), and a leak
    of 5e-3 N m s would not be."""
    tr = closed_loop.simulate(scenario.load("wheels-los-a").replace(**{"simulation.duration": 20.0}))
    m = wheel_checks.assess(tr)["checks"]["momentum"]
    assert m["holds"] and m["tolerance"] < 5e-3, m
