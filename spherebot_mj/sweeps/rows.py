"""What a row of a sweep's table holds: one run's parameters, its verdicts and the numbers they
rest on, from the batched engine's results (:func:`rows_for`), or why a draw made no valid
robot (:func:`invalid_row`). :mod:`.runner` writes the rows, chunk by chunk, and merges them
into ``results.csv``; :mod:`spherebot_mj.report.sweep` reads them back.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..actuation import motors
from ..checks import artefacts, claims, feasibility, metrics
from ..checks import wheels as wheel_checks
from . import belief
from .plan import SweepSpec


def _flat(key: str, value: Any) -> dict[str, Any]:
    if isinstance(value, (list, tuple)):
        out: dict[str, Any] = {}
        for i, v in enumerate(value):
            out.update(_flat(f"{key}[{i}]", v))
        return out
    return {key: value}


def _nanmax(a: np.ndarray) -> float | None:
    return float(np.nanmax(a)) if np.isfinite(a).any() else None


def rows_for(spec: SweepSpec, results: Any, order: list[int], scenarios: list[Any]) -> list[dict]:
    """Table rows from engine results (``order``: the run indices, in result order).

    Claims are judged as ``validate`` judges them: the largest error over the tail
    of the run against the scenario's ``[checks]`` tolerances; ``claims_hold`` means every
    claim the run's law guarantees holds, and ``converged`` that they hold in a run that is a
    result, as ``validate`` requires too: ``excluded`` says why a run whose claims hold is none
    (its contact an artefact, :mod:`~spherebot_mj.checks.artefacts`; with wheels, a motor at its
    limit in more than half of the last quarter, or a wheel past 95 % of its no-load speed,
    :mod:`~spherebot_mj.checks.wheels`).
    """
    rows = []
    for j, (index, s) in enumerate(zip(order, scenarios)):
        ch = s.checks
        t = results.t
        after = t >= min(ch.settle_time, t[-1])
        pe, se, lt = results.position_error[j], results.spin_error[j], results.los_tilt_deg[j]
        slip = results.slip_speed[j]  # NaN where the ball is off the floor
        reason = results.diverged[j]
        ok = reason is None
        law_failed = bool(results.law_failed[j])
        loss, airborne = metrics.contact_loss(t, np.isnan(slip), s.contact.solref[0])
        pos_holds = ok and claims.judge(t, pe, ch.position_tolerance, ch)[0]
        spin_holds = ok and claims.judge(t, se, ch.spin_tolerance, ch)[0]
        los_holds = ok and claims.judge(t, claims.los_error(lt, s.los_direction), ch.los_tolerance_deg, ch)[0]
        settle = metrics.settle_time_of(t, pe, se, ch) if ok else None
        claims_hold = all({"position": pos_holds, "spin": spin_holds,
                           "line_of_sight": los_holds}[c] for c in s.law.guarantees)
        contact = _contact_columns(results, j, s, ok)
        wheel = _wheel_columns(results, j, ok)
        excluded = _exclusions(contact, wheel) if ok else []
        R0 = np.array(s.initial.rotation)
        row: dict[str, Any] = {"run": index}
        for key, value in spec.parameters(index).items():
            row.update(_flat(key, value))
        row.update({
            "initial_los_tilt_deg": float(np.degrees(np.arccos(np.clip(R0[2, 2], -1, 1)))),
            "initial_distance": float(np.hypot(*s.initial.position)),
            "final_position_error": float(pe[-1]) if ok else None,
            "final_los_tilt_deg": float(lt[-1]) if ok else None,
            "final_spin_error": float(se[-1]) if ok else None, "settling_time": settle,
            "position_holds": pos_holds, "spin_holds": spin_holds,
            "line_of_sight_holds": los_holds,
            # what the law guarantees: position and spin (paper), and line of sight (los), in a
            # run that is a result (not excluded)
            "claims_hold": claims_hold, "converged": claims_hold and not excluded,
            "excluded": "; ".join(excluded),
            "max_slip_speed": _nanmax(slip[after]) if ok else None,
            "max_friction_utilization": _nanmax(results.friction_utilization[j]) if ok else None,
            "longest_contact_loss_s": loss if ok else None,
            "airborne": bool(ok and airborne),
            "slip_free": bool(ok and not airborne and np.isfinite(slip[after]).any()
                              and np.nanmax(slip[after]) <= ch.slip_tolerance),
            "diverged": not ok and not law_failed, "law_failed": law_failed,
            "diverged_reason": reason or "",
            **contact, **wheel, **feasibility_columns(s),
            "wall_time_s": results.wall_time_s / len(order),
        })
        row.update(belief.columns(s, results, j, ok, converged=row["converged"]))  # estimated runs only
        rows.append(row)
    return rows


WHEEL_COLUMNS = ("peak_wheel_speed", "peak_speed_fraction", "saturated_fraction", "saturated_tail_fraction",
                 "peak_motor_torque", "mechanical_work", "electrical_energy", "peak_electrical_power")
EXCLUSIONS = {  # a row's excluded reasons, as the report counts them
    "contact": "a contact artefact",
    "saturation": "a motor at its limit in more than half of the last quarter",
    "speed": "a wheel past 95 % of its no-load speed",
}


def _wheel_columns(results: Any, j: int, ok: bool) -> dict[str, Any]:
    """A wheeled robot's columns (checks/wheels.py's formulas): peaks, time at a limit, energy,
    ``wheels_within_limits`` and ``saturation_holds`` (the single run's verdicts); none for body
    torques."""
    if not results.wheels:
        return {}
    w = results.wheels[j]
    row = {k: (w.get(k) if ok else None) for k in WHEEL_COLUMNS}
    frac, tail = w["peak_speed_fraction"], w.get("saturated_tail_fraction")
    row["wheels_within_limits"] = bool(ok and frac is not None and frac <= motors.NEAR_NO_LOAD)
    row["saturation_holds"] = bool(ok and tail is not None and tail <= wheel_checks.SATURATED_TAIL)
    return row


def _contact_columns(results: Any, j: int, s: Any, ok: bool) -> dict[str, Any]:
    """The contact-artefact verdict of a row (:func:`spherebot_mj.checks.artefacts.judge`, as a
    single MuJoCo run's): ``contact_physical``, ``artefact_reason``, the deepest penetration over
    the radius and the largest push over the weight; none from an engine without them."""
    if getattr(results, "penetration", None) is None or results.normal_force_over_weight is None:
        return {}
    if not ok:
        return {"contact_physical": False, "artefact_reason": "", "max_penetration_over_radius": None,
                "max_normal_force_over_weight": None}
    weight = s.robot.mass * s.simulation.gravity
    a = artefacts.judge(s, t=results.t, penetration=results.penetration[j],
                        normal_force=results.normal_force_over_weight[j] * weight, xy=None,
                        lost=np.isnan(results.slip_speed[j]))
    return {"contact_physical": not a["artefact"], "artefact_reason": "; ".join(a["reasons"]),
            "max_penetration_over_radius": a["max_penetration_over_radius"],
            "max_normal_force_over_weight": a["max_normal_force_over_weight"]}


def _exclusions(contact: dict[str, Any], wheel: dict[str, Any]) -> list[str]:
    """Why a run that ran is no result (:data:`EXCLUSIONS`' texts), [] when it is one."""
    out = []
    if contact and not contact["contact_physical"]:
        out.append(EXCLUSIONS["contact"])
    if wheel and not wheel["saturation_holds"]:
        out.append(EXCLUSIONS["saturation"])
    if wheel and not wheel["wheels_within_limits"]:
        out.append(EXCLUSIONS["speed"])
    return out


def feasibility_columns(s: Any) -> dict[str, Any]:
    """A wheeled robot's start against the closed-form bounds (checks/feasibility.py), known
    before the run: ``feasible``, its horizontal momentum about the contact point
    ``momentum_horizontal`` (N m s) and the most the wheels hold so, ``horizontal_limit`` (N m s;
    NaN where no closed form applies); none where the bounds do not apply."""
    f = feasibility.assess(s, "mujoco")
    if f is None:
        return {}
    return {"feasible": f.feasible, "momentum_horizontal": f.horizontal,
            "horizontal_limit": f.horizontal_limit if f.horizontal_limit is not None else float("nan")}


def invalid_row(spec: SweepSpec, index: int, reason: str) -> dict[str, Any]:
    row: dict[str, Any] = {"run": index}
    try:
        for key, value in spec.parameters(index).items():
            row.update(_flat(key, value))
    except Exception:  # noqa: BLE001 - the parameters themselves could not be drawn
        pass
    row.update({k: None for k in ("initial_los_tilt_deg", "initial_distance", "final_position_error",
                                  "final_los_tilt_deg", "final_spin_error", "settling_time",
                                  "max_slip_speed", "max_friction_utilization")})
    row.update({"position_holds": False, "spin_holds": False, "line_of_sight_holds": False,
                "longest_contact_loss_s": None, "claims_hold": False,
                "converged": False, "excluded": "", "airborne": False, "slip_free": False, "diverged": True,
                "law_failed": False,
                "diverged_reason": f"not a valid scenario: {reason}", "wall_time_s": 0.0})
    return row
