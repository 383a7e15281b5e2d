"""Metrics of a trajectory: errors over time, V(t), settling, contact summaries.

Names carry units: ``position_error`` (m), ``los_tilt_deg`` (deg),
``spin_error`` (rad/s, |R w - e3|), ``settling_time`` (s).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .. import measures
from ..control.gains import Gains
from ..control.paper import lyapunov
from ..sim.trajectory import Trajectory


def position_error(tr: Trajectory) -> np.ndarray:
    """|(x, y)| (N,), m: distance of the centre from the target (above the origin), within the
    plane it rolls in on a slope (:func:`spherebot_mj.measures.position_error`)."""
    return measures.position_error(tr.position[:, :2], tr.scenario.ground.tilted)


def spatial_angular_velocity(tr: Trajectory) -> np.ndarray:
    """R w (N, 3), rad/s, world frame."""
    return measures.spatial_angular_velocity(tr.rotation, tr.angular_velocity)


def spin_error(tr: Trajectory) -> np.ndarray:
    """|R w - s e3| (N,), rad/s: distance from the spin about the vertical the law claims
    (the paper's: s = 1 rad/s; the line-of-sight law: its parameter s)."""
    return measures.spin_error(tr.rotation, tr.angular_velocity, tr.scenario.spin_rate)


def line_of_sight(tr: Trajectory) -> np.ndarray:
    """Z_b = R e3 (N, 3), the body axis that is the line of sight, world frame."""
    return tr.rotation[:, :, 2]


def los_tilt_deg(tr: Trajectory) -> np.ndarray:
    """Angle between Z_b and Z_i (N,), degrees, in [0, 180]."""
    return measures.los_tilt_deg(tr.rotation)


def lyapunov_function(tr: Trajectory) -> np.ndarray | None:
    """The paper's V(t) (N,), J, with the controller's parameters (see
    ``control.paper.lyapunov``); None for a law that has no such function."""
    if not tr.scenario.law.lyapunov:
        return None
    return lyapunov(tr.position, tr.rotation, tr.angular_velocity, Gains.from_scenario(tr.scenario))


def settling_time(tr: Trajectory) -> float | None:
    """First time (s) after which position and spin errors stay within the checks' tolerances.

    None if the run never settles (still outside at its last sample).
    """
    return settle_time_of(tr.t, position_error(tr), spin_error(tr), tr.scenario.checks)


def settle_time_of(
    t: np.ndarray, position_err: np.ndarray, spin_err: np.ndarray, checks: Any
) -> float | None:
    """:func:`settling_time` on arrays (N,): shared with the sweep's rows."""
    inside = (position_err <= checks.position_tolerance) & (spin_err <= checks.spin_tolerance)
    if not inside[-1]:
        return None
    outside = np.flatnonzero(~inside)
    return float(t[0] if outside.size == 0 else t[outside[-1] + 1])


# A ball driven by internal torques on flat ground cannot rise (the normal force is
# m g + m z'' >= 0): contact lost for a sample or two is MuJoCo's soft contact letting go
# while the ball slides (lifts of tenths of a millimetre), not flight. A loss counts as
# "airborne" only when it lasts longer than this many contact time constants (solref[0]).
AIRBORNE_TIME_CONSTANTS = 5.0


def contact_loss(t: np.ndarray, no_contact: np.ndarray, timeconst: float) -> tuple[float, bool]:
    """(the longest time without contact (s), airborne): the longest run of consecutive
    samples of ``no_contact`` (N,) on the grid ``t``, and whether it lasted more than
    :data:`AIRBORNE_TIME_CONSTANTS` contact time constants ``timeconst`` (s)."""
    mask = np.asarray(no_contact, bool)
    if not mask.any():
        return 0.0, False
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    period = float(t[1] - t[0]) if len(t) > 1 else 0.0
    longest = float(runs.max()) * period
    return longest, bool(longest > AIRBORNE_TIME_CONSTANTS * timeconst)


def lyapunov_summary(V: np.ndarray) -> dict[str, Any]:
    """Is V non-increasing? ``max_increase`` is the largest rise between samples, J.

    Counted as non-increasing when no rise exceeds 1e-8 V(0) (the idealized models'
    integration tolerance is 1e-10; MuJoCo's contact is not the paper's model, so a
    rise there is a finding, not an error).
    """
    rises = np.diff(V)
    max_rise = float(rises.max(initial=0.0))
    return {
        "initial": float(V[0]),
        "final": float(V[-1]),
        "max_increase": max(max_rise, 0.0),
        "non_increasing": bool(max_rise <= 1e-8 * max(abs(float(V[0])), 1e-300)),
    }


def final_state(tr: Trajectory) -> dict[str, Any]:
    """The fields ``simulate`` writes under ``final`` in metrics.json."""
    return {
        "time": float(tr.t[-1]),
        "position": tr.position[-1, :2].tolist(),
        "position_error": float(position_error(tr)[-1]),
        "los_tilt_deg": float(los_tilt_deg(tr)[-1]),
        "spin_error": float(spin_error(tr)[-1]),
        "angular_velocity": tr.angular_velocity[-1].tolist(),
        "spatial_angular_velocity": spatial_angular_velocity(tr)[-1].tolist(),
        "line_of_sight": line_of_sight(tr)[-1].tolist(),
    }


def controller_summary(tr: Trajectory) -> dict[str, Any]:
    """``{"law", "path", "params"}``: the law, how it ran (compiled C callback or Python),
    and its parameters (beliefs aside)."""
    s = tr.scenario
    given = tr.info.get("controller", {})
    path = given.get("path", "python" if tr.model != "mujoco" else "compiled")
    return {"law": s.controller.law, "path": path, "params": s.controller.law_params}


def summarize(tr: Trajectory) -> dict[str, Any]:
    """All metrics of a run as plain JSON-ready data."""
    out: dict[str, Any] = {
        "scenario": tr.scenario.name,
        "model": tr.model,
        "final": final_state(tr),
        "settling_time": settling_time(tr),
        "controller": controller_summary(tr),
        "lyapunov": None if (V := lyapunov_function(tr)) is None else lyapunov_summary(V),
        "max_torque": float(np.max(np.abs(tr.torque))) if len(tr) else None,
        "info": dict(tr.info),
    }
    if tr.scenario.wheels is not None:
        from .wheels import assess

        out["wheels"] = assess(tr)
        from .feasibility import assess as feasible

        if (f := feasible(tr.scenario, tr.model)) is not None:  # known before the run
            out["feasibility"] = {**f.as_dict(), "sentence": f.sentence()}
    ex = tr.extras
    if "belief_position" in ex and len(tr):
        from .belief import summary as belief_summary

        out["belief"] = belief_summary(tr, out["final"])
    if "mu_required" in ex:
        out["max_mu_required"] = float(np.max(ex["mu_required"]))
    if "slip_speed" in ex:
        settle = tr.scenario.checks.settle_time
        after = tr.t >= min(settle, tr.t[-1])
        util = ex["friction_utilization"]
        slip = ex["slip_speed"]  # NaN where the ball is off the floor
        longest, airborne = contact_loss(tr.t, ex["contact_count"] == 0, tr.scenario.contact.solref[0])
        out["contact"] = {
            "max_slip_speed": float(np.nanmax(slip)) if np.isfinite(slip).any() else None,
            "max_slip_speed_after_settle": float(np.nanmax(slip[after]))
            if np.isfinite(slip[after]).any() else None,
            "contact_gap_samples": int(np.sum(ex["contact_count"] == 0)),
            "longest_contact_loss_s": longest,
            "airborne": airborne,
            "settle_time": settle,
            "max_friction_utilization": float(np.nanmax(util)) if np.isfinite(util).any() else None,
            "max_penetration": float(np.max(ex["penetration"])),
            "min_contact_count": int(np.min(ex["contact_count"])),
            "max_contact_count": int(np.max(ex["contact_count"])),
            "min_normal_force": float(np.min(ex["normal_force"])),
        }
    return out
