"""The report's "On real ground" section: friction patches, obstacles and bumps, from
:mod:`spherebot_mj.validation.floor`."""

from __future__ import annotations

from typing import Any

from .page import MODEL_NAMES, esc, num, table

LEAD = (
    "<p>The paper's proof, and both idealized models, are for a plane of one friction with nothing on "
    "it. Here MuJoCo's ball meets patches of another friction (drawn yellow; the floor's friction is "
    "set to the one under the ball before every step), obstacles standing on the floor (grey) and "
    "bumps (smooth spherical caps, light brown), "
    "while the idealized models roll on the plain floor, so the gap between them is what the ground "
    "costs. A patch can be crossed without slip only where the friction the rolling model needs along "
    "its path stays below the patch's. Tipping a ball at rest over an obstacle of height h takes a "
    "torque above m g r sin θ, cos θ = (r − h) / r; its edge alone carries the ball over with friction "
    "above tan θ (with less the edge slips and only the floor's push and the ball's speed get it over; a "
    "ball with speed can also do with less torque). A bump of height h cut from a sphere of radius R "
    "takes that torque with cos θ = (r + R − h) / (r + R), from rest in the crease at its foot. The "
    "claims are measured below, not required.</p>")


def html(fl: dict[str, Any]) -> str:
    """One scenario's patches and obstacles, and where each model's run ended."""
    parts = []
    art = fl.get("artefact") or {}
    if art.get("artefact"):
        parts.append("<p class=\"bad\"><b>MuJoCo's run is a contact artefact, not a result</b>: "
                     + esc("; ".join(art["reasons"])) + ". What it did on this ground (below) says nothing "
                     "about the robot: a rigid ball would not (see "
                     "<code>spherebot_mj/checks/artefacts.py</code> "
                     "for the limits and why).</p>")
    if fl["patches"]:
        rows = []
        for p in fl["patches"]:
            x0, y0, x1, y1 = p["rect"]
            need = p.get("rolling_needs")
            verdict = ("—" if need is None else
                       f"{need:.3g}: {'slip is certain' if p['slip_predicted'] else 'no slip needed'}")
            rows.append([f"x {x0:g}…{x1:g} m, y {y0:g}…{y1:g} m", f"{p['friction']:g}", verdict,
                         num(p.get("time_over_s"), "s"), num(p.get("peak_use_over")),
                         num(_mm(p.get("peak_slip_over")), "mm/s"),
                         num(_mm(p.get("peak_slip_elsewhere")), "mm/s")])
        parts.append(f"<p>The floor's friction is {fl['floor_friction']:g}.</p>" + table(
            ["patch", "friction", "rolling model needs there", "MuJoCo's time over it",
             "friction use over it", "peak slip over it", "peak slip elsewhere"], rows))
    if fl["obstacles"]:
        rows = []
        for o in fl["obstacles"]:
            x, y, length, width, h, yaw = o["box"]
            most = o["most_torque"]
            torque = "unlimited" if most is None else f"{most:.3g} N m"
            grip = f"{o['climb_friction']:.3g} (the contact's: {o['friction']:g})"
            can = "yes" if o["can_push_over"] else "no"
            crossed = o.get("crossed")
            rows.append([f"{h * 100:g} cm high, {length:g} × {width:g} m at ({x:g}, {y:g}), {yaw:g}°",
                         num(o["climb_torque"], "N m"), grip, torque, can,
                         "—" if crossed is None
                         else (f"yes, at {o['first_over_s']:.3g} s" + (" (an artefact)" if art.get("artefact")
                                                                       else "") if crossed else "no"),
                         num(_mm(o.get("rose")), "mm"), num(o.get("peak_torque"), "N m")])
        parts.append(table(["obstacle", "torque to tip over from rest", "edge friction to carry it",
                            "the actuators' most on the shell (any direction)", "torque enough from rest",
                            "MuJoCo's centre got over it", "centre rose by", "peak torque on the shell"],
                           rows))
    b = fl.get("bumps")
    if b:
        enough = "enough" if b["can_push_over"] else "too little"
        most = ("the actuators are unlimited" if b["most_torque"] is None else
                f"the actuators give the shell at most {b['most_torque']:.3g} N m ({enough} from rest)")
        parts.append(
            f"<p>A rough floor: {b['count']} bumps (smooth spherical caps, seed {b['seed']}) up to "
            f"{b['amplitude'] * 100:g} cm high, {b['wavelength'] / 2:g} m across, one per "
            f"{b['wavelength']:g} m within ±{b['extent']:g} m. The tallest ({b['tallest'] * 100:.3g} cm, "
            f"slopes up to {b['steepest_deg']:.3g}°) takes {b['climb_torque']:.3g} N m to tip over from rest "
            f"in the crease at its foot; {most}. MuJoCo's centre crossed {b.get('crossed', '—')} of them, "
            f"over them {num(b.get('time_on_s'), 's')} in all, and rose by up to "
            f"{num(_mm(b.get('rose')), 'mm')}.</p>")
    hf = fl.get("heightfield")
    if hf:
        hx, hy, top = hf["size"]
        rose = num(_mm(hf.get("rose")), "mm")
        parts.append(
            f"<p>A height field from {esc(hf['file'])}: {hf['samples'][1]} × {hf['samples'][0]} "
            f"samples over {2 * hx:g} × {2 * hy:g} m (cells of {hf['cell']:.3g} m), up to "
            f"{top * 100:g} cm, its lowest value 1 mm below the floor. MuJoCo's ball meets its "
            "triangles' edges, which cost a rolling ball speed (on a flat field of 0.5 m cells, 4.7 % "
            f"in 5 s at 1 m/s: scripts/study_ground.py); its centre rose by up to {rose}.</p>")
    rows = [[MODEL_NAMES[m] + (" (plain floor)" if m != "mujoco" else ""), num(r["position_error"], "m"),
             num(r["spin_error"], "rad/s"), f"{r['tilt_deg']:.3g}°"] for m, r in fl["models"].items()]
    parts.append("<p>Where each run ended:</p>" + table(
        ["model", "position error", "spin error", "Z_b from the vertical"], rows))
    return "".join(parts)


def _mm(x: float | None) -> float | None:
    return None if x is None else 1e3 * x
