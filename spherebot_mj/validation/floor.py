"""What friction patches and obstacles do to a run (``validate``'s "On real ground").

The idealized models roll on the plain floor; MuJoCo's ball meets the patches and obstacles
(:class:`~spherebot_mj.scenario.sections.Ground`). For each, from the stored runs:

* a patch: how long the centre was over it, the friction the rolling model needs along its
  own path there (it knows no patch: where that exceeds the patch's friction, rolling without
  slip is impossible there, whatever the law), and MuJoCo's friction use and slip over it
  and elsewhere;
* an obstacle: whether the centre crossed its footprint (got over it, or onto it), how high it
  rose, and what a ball at rest against its edge needs to tip over it: the torque
  (:func:`spherebot_mj.ground.climb_torque`) against the most the actuators can give the shell
  in any direction (an upper bound: the edge takes the part about its own axis), and the
  friction tan(theta) with which the edge alone can carry the ball over
  (:func:`spherebot_mj.ground.climb_friction`; with less the edge slips, and only the floor's
  push and the ball's speed can get it over) against the contact's;
* MuJoCo's run: whether it is a contact artefact (:mod:`spherebot_mj.checks.artefacts`: deep
  penetration, force spikes, a wall climbed), which the report then says instead of a result.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np

from .. import ground, heightfield, measures
from ..checks import artefacts
from ..scenario import Scenario
from ..sim.trajectory import Trajectory


def _over_patch(xy: np.ndarray, patch: tuple) -> np.ndarray:
    return ground.in_patch(xy[:, 0], xy[:, 1], patch)


def _over_box(xy: np.ndarray, box: tuple) -> np.ndarray:
    u, v = ground.box_axes(xy[:, 0], xy[:, 1], box)
    return (np.abs(u) <= 0.5 * box[2]) & (np.abs(v) <= 0.5 * box[3])


def _peak(x: np.ndarray | None, where: np.ndarray) -> float | None:
    """The largest finite value of ``x`` where ``where`` holds (None: none there)."""
    if x is None or not where.any() or not np.isfinite(x[where]).any():
        return None
    return float(np.nanmax(x[where]))


def most_shell_torque(s: Scenario) -> float | None:
    """The largest torque (N m) the actuators can put on the shell in any direction: with
    wheels, the largest |sum u_i a_i| with |u_i| <= stall (at a wheel at rest); with body
    torques, |limit| (None: unlimited)."""
    w = s.wheels
    if w is None:
        lim = s.actuators.torque_limit
        return None if lim is None else float(np.linalg.norm(lim))
    axes = np.asarray(w.axes, dtype=float)
    axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    return max(float(np.linalg.norm(np.array(signs) @ axes)) * w.max_torque
               for signs in itertools.product((-1.0, 1.0), repeat=len(axes)))


def shell_torque(tr: Trajectory) -> np.ndarray:
    """|torque on the shell| (N,) N m: the body torque, or with wheels |sum u_i a_i|."""
    if tr.motor_torque is not None and tr.scenario.wheels is not None:
        axes = np.asarray(tr.scenario.wheels.axes, dtype=float)
        axes = axes / np.linalg.norm(axes, axis=1, keepdims=True)
        return np.linalg.norm(tr.motor_torque @ axes, axis=1)
    return np.linalg.norm(tr.torque, axis=1)


def floor(s: Scenario, main: dict[str, Trajectory | None]) -> dict[str, Any]:
    """The patches and obstacles of ``s`` against its main runs (see the module's docstring)."""
    rate = s.simulation.sample_rate
    mj, rolling = main.get("mujoco"), main.get("rolling")
    out: dict[str, Any] = {"floor_friction": s.contact.friction, "patches": [], "obstacles": [],
                           "bumps": None, "models": {}}
    for model, tr in main.items():  # where each run ended: the plain floor's and MuJoCo's
        if tr is not None and len(tr):
            R, w = tr.rotation[-1], tr.angular_velocity[-1]
            out["models"][model] = {"position_error": float(measures.position_error(tr.position[-1, :2])),
                                    "spin_error": float(measures.spin_error(R, w, s.spin_rate)),
                                    "tilt_deg": float(measures.los_tilt_deg(R))}
    for i, patch in enumerate(s.ground.patches):
        row: dict[str, Any] = {"index": i, "rect": list(patch[:4]), "friction": patch[4]}
        if rolling is not None and "mu_required" in rolling.extras and len(rolling):
            on = _over_patch(rolling.position[:, :2], patch)
            need = rolling.extras["mu_required"][on]
            row["rolling_time_over_s"] = float(on.sum() / rate)
            row["rolling_needs"] = float(need.max()) if need.size else None
            row["slip_predicted"] = bool(need.size and need.max() > patch[4])
        if mj is not None and len(mj):
            on = _over_patch(mj.position[:, :2], patch)
            row["time_over_s"] = float(on.sum() / rate)
            slip = mj.extras.get("slip_speed")
            util = mj.extras.get("friction_utilization")
            row["peak_slip_over"] = _peak(slip, on)
            row["peak_use_over"] = _peak(util, on)
            off = ~on
            row["peak_slip_elsewhere"] = _peak(slip, off)
        out["patches"].append(row)
    if mj is not None and len(mj):
        out["artefact"] = artefacts.assess(mj)
    most = most_shell_torque(s)
    r, mgr = s.robot.radius, s.robot.mass * s.simulation.gravity * s.robot.radius
    for i, box in enumerate(s.ground.obstacles):
        h = box[4]
        need = ground.climb_torque(h, r, mgr)
        grip = ground.climb_friction(h, r)
        enough_grip = s.contact.friction >= grip
        row = {"index": i, "box": list(box), "height": h, "climb_torque": need, "most_torque": most,
               "climb_friction": grip, "friction": s.contact.friction,
               "edge_holds": enough_grip, "can_push_over": most is None or bool(most > need)}
        if mj is not None and len(mj):
            on = _over_box(mj.position[:, :2], box)
            rest = float(np.median(mj.position[: max(2, len(mj) // 100), 2]))
            peak = shell_torque(mj)
            row.update(crossed=bool(on.any()), first_over_s=float(mj.t[np.argmax(on)]) if on.any() else None,
                       rose=float(mj.position[:, 2].max() - rest),
                       peak_torque=float(peak.max()) if len(peak) else None)
        out["obstacles"].append(row)
    if s.bumps:
        out["bumps"] = _bumps(s, mj, most, mgr)
    g = s.ground
    if g.heightfield is not None and g.heightfield_size is not None:
        field = heightfield.read(g.heightfield)
        hx, hy, top = g.heightfield_size
        row = {"file": g.heightfield, "size": [hx, hy, top], "samples": list(field.shape),
               "cell": min(2 * hx / (field.shape[1] - 1), 2 * hy / (field.shape[0] - 1))}
        if mj is not None and len(mj):
            rest = float(np.median(mj.position[: max(2, len(mj) // 100), 2]))
            row["rose"] = float(mj.position[:, 2].max() - rest)
        out["heightfield"] = row
    return out


def _bumps(s: Scenario, mj: Trajectory | None, most: float | None, mgr: float) -> dict[str, Any]:
    """The rough floor: its tallest bump's closed forms (the torque to tip over it from rest in
    the crease at its foot, its steepest slope), and how many bumps MuJoCo's centre crossed."""
    bumps = np.array(s.bumps)  # (n, 4): x, y, h, R
    g = s.ground
    rho = 0.25 * g.roughness_wavelength
    x, y, h, R = bumps[np.argmax(bumps[:, 2])]
    need = ground.climb_torque(float(h), s.robot.radius, mgr, float(R))
    row: dict[str, Any] = {
        "count": len(bumps), "amplitude": g.roughness_amplitude, "wavelength": g.roughness_wavelength,
        "extent": g.roughness_extent, "seed": g.roughness_seed, "tallest": float(h),
        "steepest_deg": float(np.degrees(np.arcsin(min(1.0, rho / R)))),
        "climb_torque": need, "most_torque": most, "can_push_over": most is None or bool(most > need)}
    if mj is not None and len(mj):
        from scipy.spatial import cKDTree

        near = cKDTree(bumps[:, :2]).query(mj.position[:, :2], distance_upper_bound=rho)
        on = np.isfinite(near[0])  # (N,): the centre over a bump's footprint, and which one
        rest = float(np.median(mj.position[: max(2, len(mj) // 100), 2]))
        row.update(crossed=len(set(near[1][on].tolist())),
                   time_on_s=float(on.sum() / s.simulation.sample_rate),
                   rose=float(mj.position[:, 2].max() - rest))
    return row
