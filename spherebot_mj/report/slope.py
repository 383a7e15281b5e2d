"""The report's "On a slope" section: the closed forms of a ball on a slope, and where each model's
run ends, from the analysis' ``slope``."""

from __future__ import annotations

from typing import Any

from .page import MODEL_NAMES, num, table

LEAD = (
    "<p>The paper's model, its kinematics and its proof are for level ground. On a slope of angle α a "
    "ball at rest with its centre fixed can only spin about the surface normal (no-slip), so the claimed "
    "spin about the vertical cannot be reached (it misses by at least |s| sin α), and a spin about the "
    "body's line of sight puts that axis along the normal, α from the vertical. Holding still takes a "
    "moment m g r sin α about the contact point, which a law without integral action pays with a "
    "position error, and friction μ ≥ tan α. The idealized rolling model and MuJoCo both roll on the "
    "slope; the paper's model does not know it (it runs as on level ground). The claims are measured "
    "below, not required.</p>")


def html(sl: dict[str, Any]) -> str:
    """One slope scenario: the closed forms, and where each model's run ends."""
    text = (f"<p>A slope of {sl['slope_deg']:g}° falling towards azimuth {sl['azimuth_deg']:g}°. Holding "
            f"still takes friction tan α = {sl['friction_to_hold']:.3g} (the contact's: {sl['friction']:g}); "
            f"the least spin error at rest is |s| sin α = {sl['least_spin_error_at_rest']:.3g} rad/s.")
    if sl["paper_offset_predicted"] is not None:
        text += (f" The paper's law holds the ball where its position torque meets gravity's moment: "
                 f"m g sin α / kp = {sl['paper_offset_predicted']:.3g} m downhill, linearised.")
    rest = sl.get("paper_rest")
    if rest:
        text += (f" Exactly (the law's torque, with the spin about the normal no-slip allows, against "
                 f"gravity's moment, solved: ground.paper_rest) {rest['downhill']:.4g} m downhill and "
                 f"{rest['across']:.3g} m across, {rest['distance']:.4g} m from the target, spinning at "
                 f"{rest['spin']:.4g} rad/s about the normal"
                 + ("" if rest["equal_moments"] else " (for a ball of equal moments, their mean; with "
                    "unequal ones it creeps around that point on a loop of a few mm)") + ".")
    rows = []
    for m, r in sl["models"].items():
        rows.append([MODEL_NAMES[m] + ("" if r["knows_the_slope"] else " (knows no slope)"),
                     num(r["downhill"], "m"), num(r["across"], "m"), num(r["final_speed"] * 1e3, "mm/s"),
                     f"{r['tilt_from_vertical_deg']:.3g}°", f"{r['tilt_from_normal_deg']:.3g}°",
                     num(r["spin_error"], "rad/s"), num(r["spin_error_about_normal"], "rad/s")])
    return text + "</p>" + table(
        ["model", "ends downhill", "across the slope", "speed at the end", "Z_b from the vertical",
         "Z_b from the normal", "spin error (about the vertical)", "about the normal"], rows)
