"""What a run of a robot with reaction wheels shows: the wheels against their limits, and the
invariants the physics keeps (:mod:`spherebot_mj.actuation.wheels`).

* ``within_limits``: every wheel stays below :data:`~spherebot_mj.actuation.motors.NEAR_NO_LOAD`
  of its no-load speed (there the motor has 5 % of its torque left: a wheel approaches its
  no-load speed only asymptotically, so reaching it is not the test).
* ``momentum``: the angular momentum about the contact point, R (I_c w + h) + m z e3 x v, is
  constant in space on a flat floor whatever the motors do (internal torques; gravity and the
  contact force act through the contact point). Judged where it must hold: sliding friction
  only (condim 3), on level ground without obstacles. Tolerance: 1e-6 of one wheel's momentum
  capacity I_a W0 in the idealized models (their integration tolerance is 1e-10); in MuJoCo,
  whose soft contact lets the ball rest 0.4 mm into the floor and creep, 7e-4 of it (2.1e-3
  N m s for the default 3 N m s): the four wheeled built-ins drift 1.9e-4 (wheels-los-a),
  2.1e-4 (los-b), 7.8e-4 (paper-a) and 5.7e-4 N m s (paper-b) over their 60 s (RK4 at 1 ms),
  so the tolerance is 2.7 times the largest, and a leak of 5e-3 N m s fails it.
* ``energy``: the kinetic energy changes by the work reaching the rotors, the motors' less the
  bearings' friction, T(t) - T(0) = int sum_i (q_i - b W_i) W_i dt. In MuJoCo that work is
  tallied at the physics rate, at every stage of the integrator, as impulse on each step's mean
  speed (:mod:`spherebot_mj.sim.work`): the work of the integrator's own update, so the balance
  is exact but for what the physics itself does (the soft contact, the discrete gyroscopic
  terms). Tolerance :data:`ENERGY_TOL` of the energy turned over, max T + int sum_i |(q_i - b
  W_i) W_i| dt: measured (residual / turnover) 4e-9 to 2e-8 on the four wheeled built-ins over
  60 s; for a law that jumps at every call (``tests/laws.py:jitter``) 2e-8 over 20 s with the
  motors at their limit 88 % of the time (and again at a 2 ms step), 5e-9 over 5 s and 3.9e-7
  over 60 s pushing the ball about (1e-3 J of 2582 J: the soft contact's own work), so the
  tolerance is 26 times the largest; a friction of the wrong sign or a term left out costs its
  whole size (the test's 0.0003 N m s bearings: 2.4 J against a tolerance of 2.5e-4 J). Where
  no tally was kept (the idealized models, whose solver has its own error control, the batched
  engine, and MuJoCo's other integrators), the work is the trapezoid rule's on the sample grid,
  within 1e-3 of the energy scale plus that rule's error, estimated as sum h |P_{i+1} - 2 P_i +
  P_{i-1}| / 12 (the power is only known at the samples).
* ``saturation``: the motors at their limit (:func:`~spherebot_mj.actuation.motors.at_limit`)
  in at most :data:`SATURATED_TAIL` of the samples of the run's last quarter
  (:data:`~spherebot_mj.actuation.motors.TAIL`): a law that has settled has left its motors'
  limits there (the wheeled built-ins: 0 %, while their whole runs spend 3 to 53 % at a limit
  on the way), and one asking far more than the motors give stays at them (100 %).
* ``saturation_time``: with torsional friction (condim >= 4) a spin about the vertical costs
  mu_t m g of external torque, which the wheels absorb until one saturates after about
  I_a W0 / (mu_t m g) seconds; the time measured against that.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..actuation import motors, wheels
from ..sim.trajectory import Trajectory

MOMENTUM_TOL = {"paper": 1e-6, "rolling": 1e-6, "mujoco": 7e-4}  # of I_a W0 (see the docstring)
ENERGY_TOL = 1e-5  # of the energy turned over, with the work tallied at the physics rate (docstring)
GRID_ENERGY_TOL = 1e-3  # of max(T, |work|), plus the quadrature's error, with the work from the samples
SATURATED_TAIL = 0.5  # the largest fraction of the last quarter's samples with a motor at its limit


def _plant_mass(tr: Trajectory) -> float:
    return 0.0 if tr.model == "paper" else tr.scenario.robot.mass


def _velocity(tr: Trajectory) -> tuple[np.ndarray, np.ndarray | float]:
    """The centre's velocity (N, 3) and height (the lever to the contact point)."""
    if "linear_velocity" in tr.extras:
        return tr.extras["linear_velocity"], tr.position[:, 2]
    r = tr.scenario.robot.radius
    return wheels.rolling_velocity(tr.rotation, tr.angular_velocity, r), r


def _energy(tr: Trajectory, T: np.ndarray, P: np.ndarray) -> dict[str, Any]:
    """The energy balance (see the module docstring): tallied work where the run kept it."""
    dt = float(tr.t[1] - tr.t[0])
    if "wheel_work" in tr.extras:
        work = tr.extras["wheel_work"]
        residual = float(np.abs(T - T[0] - work).max())
        turnover = float(np.abs(T).max()) + float(np.sum(np.abs(P)) * dt)
        etol = ENERGY_TOL * max(turnover, 1e-12)
        return {"holds": residual <= etol, "value": residual, "tolerance": etol,
                "detail": f"T(t) - T(0) - work within {residual:.3g} J, the work tallied at every stage of "
                          f"the physics (tolerance {etol:.3g} J, {ENERGY_TOL:g} of the {turnover:.4g} J "
                          f"turned over; work {work[-1]:.4g} J)"}
    work = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * dt)])
    residual = float(np.abs(T - T[0] - work).max())
    # the trapezoid rule's own error on the sample grid, h^3 |P''| / 12 an interval, P'' from
    # second differences: a motor switching within a sample costs the quadrature, not physics
    quad = float(np.sum(np.abs(np.diff(P, 2))) * dt / 12.0) if len(P) > 2 else 0.0
    etol = GRID_ENERGY_TOL * max(float(np.abs(T).max()), float(np.abs(work).max()), 1e-12) + quad
    return {"holds": residual <= etol, "value": residual, "tolerance": etol,
            "detail": f"T(t) - T(0) - work within {residual:.3g} J (tolerance {etol:.3g} J, of which "
                      f"{quad:.3g} J the sample grid's quadrature; work {work[-1]:.4g} J)"}


def assess(tr: Trajectory) -> dict[str, Any]:
    """The wheels' summary (:func:`~spherebot_mj.actuation.motors.summary`) with the checks
    above, as plain data; {} for a robot without wheels."""
    s = tr.scenario
    if s.wheels is None or len(tr) < 2:
        return {}
    w = s.wheels
    out = motors.summary(tr.t, tr.wheel_speed, tr.motor_torque, w.max_torque, w.max_speed)
    capacity = w.inertia[0] * w.max_speed
    limit_text = (f"peak {out['peak_wheel_speed']:.4g} rad/s, "
                  f"{out['peak_speed_fraction']:.1%} of the no-load speed {w.max_speed:g} rad/s"
                  if np.isfinite(w.max_speed) else "no speed limit")
    checks = {"within_limits": {
        "holds": bool(out["peak_speed_fraction"] is not None
                      and out["peak_speed_fraction"] <= motors.NEAR_NO_LOAD),
        "value": out["peak_speed_fraction"], "tolerance": motors.NEAR_NO_LOAD, "detail": limit_text}}
    v, z = _velocity(tr)
    mass = _plant_mass(tr)
    finite = np.isfinite(tr.motor_torque).all(axis=1)
    M = wheels.contact_momentum(tr.rotation, tr.angular_velocity, tr.wheel_speed, v, z, s, mass)
    drift = float(np.linalg.norm(M - M[0], axis=1).max())
    out["momentum_drift"] = drift
    out["initial_momentum"] = M[0].tolist()
    # sliding friction only, on level ground with nothing to push against: no external moment
    # about the contact point (a slope's gravity or an obstacle's push is one)
    flat = s.contact.condim == 3 and s.ground.tilted is None and not s.ground.shapes
    scale = capacity if np.isfinite(capacity) else max(float(np.abs(M).max()), 1.0)
    tol = MOMENTUM_TOL.get(tr.model, 1e-2) * scale
    if flat:
        checks["momentum"] = {"holds": drift <= tol, "value": drift, "tolerance": tol,
                              "detail": f"|R M(t) - R M(0)| <= {drift:.3g} N m s (tolerance {tol:.3g})"}
    T = wheels.kinetic_energy(tr.angular_velocity, tr.wheel_speed, v, s, mass)
    P = motors.power(tr.motor_torque, tr.wheel_speed) - w.friction * np.sum(tr.wheel_speed ** 2, axis=1)
    if finite.all() and flat and s.ground.plain:  # rolling without slip loses no energy (a patch: slip)
        checks["energy"] = _energy(tr, T, P)
    if out["saturated_tail_fraction"] is not None:
        f = out["saturated_tail_fraction"]
        checks["saturation"] = {
            "holds": bool(f <= SATURATED_TAIL), "value": f, "tolerance": SATURATED_TAIL,
            "detail": f"a motor at its limit in {f:.0%} of the run's last quarter (at most "
                      f"{SATURATED_TAIL:.0%}), {out['saturated_fraction']:.0%} of the whole run"}
    if s.contact.torsional_friction > 0:
        g = s.simulation.gravity
        predicted = capacity / (s.contact.torsional_friction * s.robot.mass * g)
        frac = np.abs(tr.wheel_speed).max(axis=1) / w.max_speed
        hit = np.flatnonzero(frac >= motors.NEAR_NO_LOAD)
        out["saturation_time"] = {"predicted": predicted,
                                  "measured": float(tr.t[hit[0]]) if hit.size else None}
    out["checks"] = checks
    return out
