"""What a wheeled robot's motors did in a run, one formula for single runs and sweep rows: when
a motor is at the limit its curve allows, their mechanical and electrical power (the DC motor
MuJoCo's affine actuator models, with its copper loss), and a run's summary (peak speeds and
torques, the time at a limit, the energy a supply must give). :mod:`.wheels` builds the
wheels; :mod:`spherebot_mj.checks.wheels` judges a run from this summary."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

AT_LIMIT = 1e-3  # a motor is at its limit within this fraction of the torque its curve allows
NEAR_NO_LOAD = 0.95  # a wheel "saturates" at this fraction of its no-load speed, where its motor
# has 5 % of its torque left: it approaches the no-load speed only asymptotically, never reaches it


def limits(scenarios: Any) -> tuple[np.ndarray, np.ndarray]:
    """(stall torque (N,), no-load speed (N,)) of each scenario's motors (inf: unlimited); every
    scenario a wheeled one."""
    if any(s.wheels is None for s in scenarios):
        raise ValueError("motors.limits: a scenario without wheels has no motors")
    return (np.array([s.wheels.max_torque for s in scenarios], dtype=float),
            np.array([s.wheels.max_speed for s in scenarios], dtype=float))


def at_limit(q: np.ndarray, W: np.ndarray, tau_s: np.ndarray | float, w0: np.ndarray | float) -> np.ndarray:
    """(..., k) bool: motor torque ``q`` (N m) at wheel speed ``W`` (rad/s) is at the edge of
    what the motor can give in that direction, tau_s (1 - W / W0) speeding up or tau_s
    braking (``tau_s``, ``w0`` broadcast, e.g. (N, 1); inf: never at a limit)."""
    with np.errstate(invalid="ignore", divide="ignore"):
        hi = np.minimum(tau_s, tau_s * (1.0 - W / w0))
        lo = np.maximum(-tau_s, -tau_s * (1.0 + W / w0))
        slack = AT_LIMIT * tau_s
        return ((q > 0) & (q >= hi - slack)) | ((q < 0) & (q <= lo + slack))


def power(q: np.ndarray, W: np.ndarray) -> np.ndarray:
    """(...,) W: the motors' mechanical power, sum_i q_i W_i (positive: they drive the wheels)."""
    return np.sum(q * W, axis=-1)


def copper(tau_s: float, w0: float) -> float | None:
    """Ohm per (N m / A)^2, R / k^2 = W0 / tau_s (s / (N m s^2) = W per (N m)^2): the winding's
    loss per squared torque of the DC motor that MuJoCo's affine actuator models. With V the
    voltage, i the current, R the winding's resistance and k the torque constant, q = k i and
    V = R i + k W give q = (k V_max / R) v - (k^2 / R) W for v = V / V_max: so tau_s = k V_max / R
    and tau_s / W0 = k^2 / R. 0 for ideal motors (no loss); None for a motor with a stall
    torque but no back-EMF (max_speed = inf), which has no such electrical model."""
    if math.isinf(tau_s):
        return 0.0
    if math.isinf(w0):
        return None
    return w0 / tau_s


def electrical_power(q: np.ndarray, W: np.ndarray, tau_s: float, w0: float) -> np.ndarray | None:
    """(..., k) W: what each motor draws from its supply, V i = q W + q^2 W0 / tau_s (the
    mechanical power and the copper loss, :func:`copper`), for torques ``q`` (N m) at speeds ``W``
    (rad/s). Negative where a braking motor returns power (q W < -q^2 W0 / tau_s). The current
    limit (MuJoCo's forcerange, |q| <= tau_s) keeps the voltage this implies within +-V_max."""
    r = copper(tau_s, w0)
    return None if r is None else q * W + r * q * q


def summary(t: np.ndarray, W: np.ndarray, q: np.ndarray, tau_s: float, w0: float) -> dict[str, Any]:
    """What the wheels of one run did, from samples t (N,), speeds W (N, k), motor torques q
    (N, k): peak and final speeds (rad/s), peak motor torque (N m), the fraction of samples
    with any motor at its limit (the whole run, and its last :data:`TAIL`), and energies
    integrated on the sample grid (J), peaks of power (W):

    * ``mechanical_work``: each motor's positive mechanical power q_i W_i, summed over the motors
      (no regeneration: none is recovered when a wheel brakes, nor passed from a braking motor
      to another), ``peak_mechanical_power`` its peak; ``mechanical_work_shared_bus`` the
      positive part of sum_i q_i W_i (a braking motor powers the others). Not what a supply
      delivers: the windings lose q^2 W0 / tau_s on top (:func:`electrical_power`);
    * ``electrical_energy``: what the supply delivers, each motor's positive electrical power
      summed (no regeneration), ``peak_electrical_power`` its peak (what the supply must be
      able to give); ``electrical_energy_shared_bus`` the positive part of the sum (a braking
      motor's returned power feeds the others; nothing goes back into the supply);
      ``copper_loss`` the windings' share. None for a motor without an electrical model.
    """
    finite = np.isfinite(q).all(axis=1) & np.isfinite(W).all(axis=1)
    keys = ("peak_wheel_speed", "final_wheel_speed", "peak_motor_torque", "saturated_fraction",
            "saturated_tail_fraction", "mechanical_work", "peak_mechanical_power",
            "mechanical_work_shared_bus", "electrical_energy", "peak_electrical_power",
            "electrical_energy_shared_bus", "copper_loss", "peak_speed_fraction")
    if not finite.any():
        return dict.fromkeys(keys)
    W, q, tt = W[finite], q[finite], t[finite]
    P = np.maximum(q * W, 0.0).sum(axis=-1)  # what the motors draw, wheel by wheel: no regeneration
    bus = np.maximum(power(q, W), 0.0)  # a shared supply: a braking motor powers the others
    dt = float(tt[1] - tt[0]) if len(tt) > 1 else 0.0
    peak = float(np.abs(W).max())
    limited = np.asarray(at_limit(q, W, tau_s, w0).any(axis=1))  # (N,) bool
    out = {
        "peak_wheel_speed": peak, "final_wheel_speed": W[-1].tolist(),
        "peak_speed_fraction": peak / w0 if np.isfinite(w0) else 0.0,
        "peak_motor_torque": float(np.abs(q).max()),
        "saturated_fraction": float(limited.mean()),
        "saturated_tail_fraction": float(limited[tail(len(limited)):].mean()),
        "mechanical_work": float(P.sum() * dt), "peak_mechanical_power": float(P.max()),
        "mechanical_work_shared_bus": float(bus.sum() * dt),
        "electrical_energy": None, "peak_electrical_power": None,
        "electrical_energy_shared_bus": None, "copper_loss": None,
    }
    Pe = electrical_power(q, W, tau_s, w0)
    if Pe is not None:
        each = np.maximum(Pe, 0.0).sum(axis=-1)
        out.update(electrical_energy=float(each.sum() * dt), peak_electrical_power=float(each.max()),
                   electrical_energy_shared_bus=float(np.maximum(Pe.sum(axis=-1), 0.0).sum() * dt),
                   copper_loss=float((Pe - q * W).sum() * dt))
    return out


TAIL = 0.25  # the run's last quarter: where a law that settles has left its motors' limits


def tail(n: int) -> int:
    """The first of ``n`` samples in the run's last :data:`TAIL` (at least the last sample)."""
    return min(int(n * (1.0 - TAIL)), n - 1)


__all__ = ["AT_LIMIT", "NEAR_NO_LOAD", "TAIL", "at_limit", "copper", "electrical_power", "limits", "power",
           "summary", "tail"]
