"""What a run of a robot with reaction wheels shows: the wheels against their limits, and the
invariants the physics keeps (:mod:`spherebot_mj.actuation.wheels`).

* ``within_limits``: every wheel stays below :data:`~spherebot_mj.actuation.wheels.NEAR_NO_LOAD`
  of its no-load speed (there the motor has 5 % of its torque left: a wheel approaches its
  no-load speed only asymptotically, so reaching it is not the test).
* ``momentum``: the angular momentum about the contact point, R (I_c w + h) + m z e3 x v, is
  constant in space on a flat floor whatever the motors do (internal torques; gravity and the
  contact force act through the contact point). Judged where it must hold: sliding friction
  only (condim 3), on level ground without obstacles. Tolerance: 1e-6 of one wheel's momentum
  capacity I_a W0 in the idealized
  models (their integration tolerance is 1e-10), 1 % in MuJoCo, whose soft contact lets the
  ball rest 0.4 mm into the floor and creep (measured: 1e-3 N m s over 60 s of los-a with
  wheels, RK4 at 1 ms, against a capacity of 3 N m s).
* ``energy``: the kinetic energy changes by the motors' work less the bearings' friction,
  T(t) - T(0) = int (sum q_i W_i - b sum W_i^2) dt, within 1e-3 of the energy scale plus the
  trapezoid rule's error on the sample grid, estimated as sum h |P_{i+1} - 2 P_i + P_{i-1}| / 12
  (the power is only known at the samples, and the motors switch within a step; MuJoCo's
  contact dissipates a little more).
* ``saturation_time``: with torsional friction (condim >= 4) a spin about the vertical costs
  mu_t m g of external torque, which the wheels absorb until one saturates after about
  I_a W0 / (mu_t m g) seconds; the time measured against that.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..actuation import wheels
from ..sim.trajectory import Trajectory

MOMENTUM_TOL = {"paper": 1e-6, "rolling": 1e-6, "mujoco": 1e-2}  # of I_a W0 (see the docstring)
ENERGY_TOL = 1e-3  # of max(T, |work|)


def _plant_mass(tr: Trajectory) -> float:
    return 0.0 if tr.model == "paper" else tr.scenario.robot.mass


def _velocity(tr: Trajectory) -> tuple[np.ndarray, np.ndarray | float]:
    """The centre's velocity (N, 3) and height (the lever to the contact point)."""
    if "linear_velocity" in tr.extras:
        return tr.extras["linear_velocity"], tr.position[:, 2]
    r = tr.scenario.robot.radius
    return wheels.rolling_velocity(tr.rotation, tr.angular_velocity, r), r


def assess(tr: Trajectory) -> dict[str, Any]:
    """The wheels' summary (:func:`~spherebot_mj.actuation.wheels.summary`) with the checks
    above, as plain data; {} for a robot without wheels."""
    s = tr.scenario
    if s.wheels is None or len(tr) < 2:
        return {}
    w = s.wheels
    out = wheels.summary(tr.t, tr.wheel_speed, tr.motor_torque, w.max_torque, w.max_speed)
    capacity = w.inertia[0] * w.max_speed
    limit_text = (f"peak {out['peak_wheel_speed']:.4g} rad/s, "
                  f"{out['peak_speed_fraction']:.1%} of the no-load speed {w.max_speed:g} rad/s"
                  if np.isfinite(w.max_speed) else "no speed limit")
    checks = {"within_limits": {
        "holds": bool(out["peak_speed_fraction"] is not None
                      and out["peak_speed_fraction"] <= wheels.NEAR_NO_LOAD),
        "value": out["peak_speed_fraction"], "tolerance": wheels.NEAR_NO_LOAD, "detail": limit_text}}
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
    P = wheels.power(tr.motor_torque, tr.wheel_speed) - w.friction * np.sum(tr.wheel_speed ** 2, axis=1)
    if finite.all():
        dt = float(tr.t[1] - tr.t[0])
        work = np.concatenate([[0.0], np.cumsum(0.5 * (P[1:] + P[:-1]) * dt)])
        residual = float(np.abs(T - T[0] - work).max())
        # the trapezoid rule's own error on the sample grid, h^3 |P''| / 12 an interval, P'' from
        # second differences: a motor switching within a sample costs the quadrature, not physics
        quad = float(np.sum(np.abs(np.diff(P, 2))) * dt / 12.0) if len(P) > 2 else 0.0
        etol = ENERGY_TOL * max(float(np.abs(T).max()), float(np.abs(work).max()), 1e-12) + quad
        if flat and s.ground.plain:  # rolling without slip loses no energy (a patch makes it slip)
            checks["energy"] = {"holds": residual <= etol, "value": residual, "tolerance": etol,
                                "detail": f"T(t) - T(0) - work within {residual:.3g} J "
                                          f"(tolerance {etol:.3g} J, of which {quad:.3g} J the sample grid's "
                                          f"quadrature; work {work[-1]:.4g} J)"}
    if s.contact.torsional_friction > 0:
        g = s.simulation.gravity
        predicted = capacity / (s.contact.torsional_friction * s.robot.mass * g)
        frac = np.abs(tr.wheel_speed).max(axis=1) / w.max_speed
        hit = np.flatnonzero(frac >= wheels.NEAR_NO_LOAD)
        out["saturation_time"] = {"predicted": predicted,
                                  "measured": float(tr.t[hit[0]]) if hit.size else None}
    out["checks"] = checks
    return out
