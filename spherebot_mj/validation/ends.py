"""Where a run ends, against the closed forms: on a slope (the rest point, the least spin
error at rest, the friction that holds it), and what the wheels hold at the end against what
the momentum bookkeeping says they must."""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import scenario as sc
from ..sim.trajectory import Trajectory


def wheel_books(tr: Trajectory) -> dict[str, Any]:
    """What the momentum bookkeeping says the wheels must hold at the end the law claims: the
    momentum about the contact point is constant in space, so at rest spinning at s about the
    vertical (w = s R^T e3, whichever body axis the run ended with up) they must hold
    h = R^T M(0) - I_c s R^T e3; against what they hold. (It takes the end's attitude, not its
    angular velocity: a run that has not reached the claimed spin shows a gap.)"""
    from ..actuation import wheels
    from ..checks.wheels import _plant_mass, _velocity

    s = tr.scenario
    v, z = _velocity(tr)
    M = wheels.contact_momentum(tr.rotation, tr.angular_velocity, tr.wheel_speed, v, z, s, _plant_mass(tr))
    R, w = tr.rotation[-1], tr.angular_velocity[-1]
    claimed = s.spin_rate * (R.T @ np.array([0.0, 0.0, 1.0]))  # the spin the law claims, body axes
    predicted = R.T @ M[0] - wheels.free_inertia(s) @ claimed
    held = wheels.momentum_vector(w, tr.wheel_speed[-1], s)
    return {"final_wheel_speed": tr.wheel_speed[-1].tolist(), "final_momentum": held.tolist(),
            "predicted_momentum": predicted.tolist(),
            "bookkeeping_gap": float(np.linalg.norm(held - predicted)),
            "final_up_axis": (R.T @ np.array([0.0, 0.0, 1.0])).tolist()}


def slope(s: sc.Scenario, main: dict[str, Trajectory | None]) -> dict[str, Any]:
    """Where each model's run ends on a slope, against the closed forms (:mod:`spherebot_mj.ground`):
    a law without integral action holds the ball where its position torque meets gravity's
    moment m g r sin(alpha) (the paper's law: m g sin(alpha) / kp downhill); at rest no-slip
    puts the spatial spin along the normal, so a spin about the vertical misses by at least
    |s| sin(alpha); holding still takes friction tan(alpha). The paper's model knows no slope."""
    from .. import ground, measures

    n = np.array(s.ground.normal)
    d = ground.downhill(n)
    across = np.cross(n, d)
    alpha = np.radians(s.ground.slope_deg)
    g, m = s.simulation.gravity, s.robot.mass
    out: dict[str, Any] = {
        "slope_deg": s.ground.slope_deg, "azimuth_deg": s.ground.slope_azimuth_deg,
        "normal": n.tolist(), "downhill": d.tolist(),
        "friction_to_hold": float(np.tan(alpha)), "friction": s.contact.friction,
        "least_spin_error_at_rest": float(abs(s.spin_rate) * np.sin(alpha)),
        "paper_offset_predicted": (float(m * g * np.sin(alpha) / s.controller.law_params["kp"])
                                   if s.controller.law == "paper" else None),
        "paper_rest": None,
        "models": {},
    }
    if s.controller.law == "paper":  # the exact rest point beside the linearisation above
        p = s.controller.law_params
        believed = s.controller.inertia or s.plant_inertia  # the J of the law's feedforward
        x, y, c = ground.paper_rest(n, weight_lever=m * g * s.robot.radius, radius=s.controller_radius,
                                    kp=p["kp"], kv=p["kv"], inertia=float(np.mean(believed)))
        at = ground.in_plane([x, y], n)
        equal = bool(np.ptp(believed) == 0.0 and np.ptp(s.plant_inertia) == 0.0)
        out["paper_rest"] = {"x": x, "y": y, "spin": c, "downhill": float(at @ d),
                             "across": float(at @ across), "distance": float(np.linalg.norm(at)),
                             "equal_moments": equal}
    for model, tr in main.items():
        if tr is None or len(tr) < 2:
            continue
        offset = ground.in_plane(tr.position[-1, :2], n)
        speed = float(np.linalg.norm(ground.in_plane(tr.position[-1, :2] - tr.position[-2, :2], n))
                      / (tr.t[-1] - tr.t[-2]))
        R = tr.rotation[-1]
        out["models"][model] = {
            "knows_the_slope": model != "paper",
            "downhill": float(offset @ d), "across": float(offset @ across),
            "final_speed": speed,
            "tilt_from_vertical_deg": float(measures.los_tilt_deg(R)),
            "tilt_from_normal_deg": float(measures.normal_tilt_deg(R, n)),
            "spin_error": float(measures.spin_error(R, tr.angular_velocity[-1], s.spin_rate)),
            "spin_error_about_normal": float(np.linalg.norm(R @ tr.angular_velocity[-1] - s.spin_rate * n)),
        }
    return out


__all__ = ["slope", "wheel_books"]
