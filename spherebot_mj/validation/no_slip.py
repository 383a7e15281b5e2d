"""Does no-slip hold in a scenario's MuJoCo run: its slip after settling against the
tolerance, its friction use inside the cone, contact never lost for long, beside the friction
the rolling model needs and the friction bracket's runs; with the words the report and
``simulate`` print."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..checks import metrics


def no_slip(s, main, T, manifest) -> dict[str, Any]:
    """The no-slip verdict of scenario ``s`` (``main``: its three runs by model, ``T``: every
    stored run by key), with the numbers it rests on."""
    mj, ro = main["mujoco"], main["rolling"]
    out: dict[str, Any] = {"friction": s.contact.friction, "slip_tolerance": s.checks.slip_tolerance,
                           "settle_time": s.checks.settle_time}
    if ro is not None:
        out["mu_required_max"] = float(ro.extras["mu_required"].max())
    if mj is None:
        out["verdict"] = "not evaluated: the MuJoCo run failed"
        out["holds"] = False
        return out
    c = metrics.summarize(mj)["contact"]
    out.update({k: c[k] for k in ("max_slip_speed", "max_slip_speed_after_settle",
                                  "max_friction_utilization", "max_penetration",
                                  "min_contact_count")})
    slip = c["max_slip_speed_after_settle"]
    slip_free = slip is not None and slip <= s.checks.slip_tolerance and not c["airborne"]
    in_cone = (c["max_friction_utilization"] or 0.0) < 1.0
    out["holds"] = bool(slip_free and in_cone and c["min_contact_count"] >= 1)
    if ro is not None:
        util = mj.extras["friction_utilization"]
        pred = ro.extras["mu_required"][: len(util)] / s.contact.friction
        out["utilization_vs_prediction_max_abs_diff"] = float(np.nanmax(np.abs(util - pred)))
    bracket = []
    for r in manifest["runs"]:
        if r["group"] == "friction" and r["scenario"] == s.name:
            tr = T.get(r["key"])
            row = dict(r["params"], status=r["status"])
            if tr is not None:
                cc = metrics.summarize(tr)["contact"]
                slip_b = cc["max_slip_speed_after_settle"]
                row["max_slip_speed_after_settle"] = slip_b
                row["slip_free"] = slip_b is not None and slip_b <= s.checks.slip_tolerance
                row["final_position_error"] = float(metrics.position_error(tr)[-1])
            bracket.append(row)
    out["friction_bracket"] = bracket
    verdict = "holds" if out["holds"] else "fails"
    out["verdict"] = (
        f"no-slip {verdict} at mu = {s.contact.friction:g}: max slip "
        f"{(slip or 0.0) * 1e3:.3g} mm/s {slip_window(s.checks.settle_time)} "
        f"(tolerance {s.checks.slip_tolerance * 1e3:g} mm/s), peak friction utilization "
        f"{(c['max_friction_utilization'] or 0):.3f}" + contact_gaps(c)
    )
    return out


def slip_window(settle_time: float) -> str:
    """Where slip was judged, in words."""
    return "over the whole run" if settle_time == 0 else f"after {settle_time:g} s"


def contact_gaps(c: dict[str, Any]) -> str:
    """The contact losses of a run's contact summary, in words ("" when there were none)."""
    if c["airborne"]:
        return (f"; off the floor for {c['longest_contact_loss_s']:.3g} s (longer than "
                f"{metrics.AIRBORNE_TIME_CONSTANTS:g} contact time constants)")
    if c["contact_gap_samples"]:
        return (f"; contact lost in {c['contact_gap_samples']} samples, at most "
                f"{c['longest_contact_loss_s']:.3g} s at a time (soft-contact let-go, not flight)")
    return ""


__all__ = ["contact_gaps", "no_slip", "slip_window"]
