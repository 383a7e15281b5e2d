"""The validation report's small HTML fragments: the tables and notes of one scenario's no-slip,
model gaps, mass and numerics studies, the contact checks, the robustness sweep's summary, a
run's video, and the run information. Each takes a part of the analysis and returns HTML."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..video import palette
from .page import esc, img, num, table


def robustness(out: Path) -> str:
    """A summary of the built-in robustness sweep, when validate ran it (DIR/robustness/)."""
    folder = out / "robustness"
    if not (folder / "results.csv").exists():
        return ""
    from . import sweep as sweep_report
    from .table import load_table, wilson

    page = sweep_report.build(folder)
    cols = load_table(folder / "results.csv")
    n, k = len(cols["run"]), int(cols["converged"].sum())
    lo, hi = wilson(k, n)
    text = (f"<h3>Robustness sweep</h3><p>{n} MuJoCo runs of the built-in <code>robustness</code> "
            f"sweep (friction, mass, random attitude and start; see "
            f"<a href='{page.relative_to(out)}'>its report</a>): {k} converged ({k / n:.0%}, "
            f"95 % interval {lo:.0%} – {hi:.0%}), {int(cols['diverged'].sum())} diverged, "
            f"{int(cols['slip_free'].sum())} slip-free.</p>")
    heat = folder / "figures" / "heatmaps.png"
    if heat.exists():
        text += img(str(heat.relative_to(out)), "robustness heatmaps")
    return text


def video(out: Path, n: str) -> str:
    """The MuJoCo run's video of scenario ``n`` with its caption, when validate made one (DIR/videos/)."""
    mp4 = out / "videos" / f"{n}.mp4"
    if not mp4.exists():
        return ""
    poster = mp4.with_suffix(".png")
    attrs = f' poster="videos/{esc(poster.name)}"' if poster.exists() else ""
    return (f'<video controls muted loop preload="metadata" width="480"{attrs} '
            f'src="videos/{esc(mp4.name)}"></video>'
            f"<p><small>{esc(video_caption(belief=_believes(out, n)))}</small></p>")


def _believes(out: Path, n: str) -> bool:
    """Whether the stored MuJoCo run of ``n`` recorded the robot's belief (its video's ghost)."""
    import json

    meta = out / "runs" / n / "main" / "mujoco.json"
    try:
        return "belief_position" in json.loads(meta.read_text()).get("units", {})
    except (OSError, ValueError, AttributeError):
        return False


def video_caption(*, belief: bool = False) -> str:
    """What the video shows: MuJoCo's ball, and its ghost (``belief``: the robot's estimate;
    else the paper's model)."""
    text = palette.caption("the robot's belief (its estimate of its centre and attitude)" if belief
                           else "the paper's model")
    return f"MuJoCo run, 4× speed. {text[0].upper()}{text[1:]}"


def no_slip(ns: dict[str, Any]) -> str:
    """One scenario's no-slip verdict and numbers, and the friction bracket around the rolling
    model's μ_min."""
    rows = [["verdict", esc(ns.get("verdict", ""))],
            ["max slip speed after settling", num(ns.get("max_slip_speed_after_settle"), "m/s")],
            ["max slip speed, whole run", num(ns.get("max_slip_speed"), "m/s")],
            ["peak friction utilization |F_t| / (μ F_n)", num(ns.get("max_friction_utilization"))],
            ["rolling model's friction needed, max μ_required", num(ns.get("mu_required_max"))],
            ["MuJoCo utilization vs μ_required / μ, max difference",
             num(ns.get("utilization_vs_prediction_max_abs_diff"))],
            ["max penetration", num(ns.get("max_penetration"), "m")]]
    text = table(["quantity", "value"], rows)
    br = ns.get("friction_bracket", [])
    if br:
        text += ("<p>Smallest friction that keeps the run slip-free: the rolling model predicts "
                 f"μ_min = max μ_required = {num(ns.get('mu_required_max'))}. MuJoCo runs just below "
                 "and above it:</p>")
        text += table(["μ", "× μ_min", "max slip after settling", "slip-free", "final position error"],
                      [[num(r["friction"]), num(r["factor"]),
                        num(r.get("max_slip_speed_after_settle"), "m/s"),
                        num(r.get("slip_free")), num(r.get("final_position_error"), "m")] for r in br])
    return text


def differences(d: dict[str, Any]) -> str:
    """The largest gaps between each pair of models of one scenario."""
    rows = [[esc(k.replace("-", " vs ")), num(v["max_position"], "m"),
             num(v["max_attitude_deg"], "deg"), num(v["max_angular_velocity"], "rad/s")]
            for k, v in d.items()]
    return table(["pair", "max position gap", "max attitude gap", "max angular velocity gap"], rows)


def mass_study(rows: list[dict[str, Any]]) -> str:
    """The mass study of one scenario: the gaps between the models as the mass shrinks."""
    return ("<p>The paper's model leaves out the torque of the contact force, whose size relative "
            "to the inertia is m r² / J. As m shrinks, MuJoCo should approach the paper's model; "
            "the rolling model should follow MuJoCo at every mass.</p>" + table(
                ["mass", "m r² / J1", "MuJoCo vs paper", "MuJoCo vs rolling", "rolling vs paper",
                 "MuJoCo final tilt", "MuJoCo settling"],
                [[num(r["mass"], "kg"), num(r["mr2_over_J1"]),
                  num(r.get("mujoco-paper_max_position"), "m"),
                  num(r.get("mujoco-rolling_max_position"), "m"),
                  num(r.get("rolling-paper_max_position"), "m"),
                  num(r.get("mujoco_final_los_tilt_deg"), "deg"),
                  num(r.get("mujoco_settling_time"), "s")] for r in rows]))


def numerics(study: dict[str, Any]) -> str:
    """The numerics study of one scenario: each integrator and timestep against the reference."""
    ref = study["reference"]
    rows = []
    for r in study["rows"]:
        if r["status"] != "ok":
            rows.append([esc(r["integrator"]), num(r["timestep"] * 1e3, "ms"), "failed", "", "", "", ""])
            continue
        verdicts = ", ".join(f"{k}: {'✔' if v else '✘'}" for k, v in r["claims"].items())
        rows.append([esc(r["integrator"]), num(r["timestep"] * 1e3, "ms"),
                     num(r["final_position_error"], "m"), num(r["final_los_tilt_deg"], "deg"),
                     num(r.get("max_position_diff"), "m"), num(r.get("final_attitude_diff_deg"), "deg"),
                     verdicts + ("" if r["verdicts_match_reference"] else " (differs!)")])
    if ref is None:
        lead = "<p><b>Every run of the study failed</b>, so there is no reference to compare with.</p>"
    elif study["verdicts_independent"]:
        lead = "<p><b>The verdicts do not depend on the integrator or timestep.</b></p>"
    else:
        lead = "<p><b>Some verdicts change with the integrator or timestep</b>: see the rows marked.</p>"
    if ref is not None:
        lead += f"<p>Reference: {esc(ref['integrator'])} at {ref['timestep'] * 1e3:g} ms.</p>"
    return lead + table(
        ["integrator", "timestep", "final position error", "final tilt",
         "max position diff from ref.", "final attitude diff from ref.", "claims"], rows)


def contact_checks(a: dict[str, Any]) -> str:
    """MuJoCo's contact against closed forms, a table per scenario."""
    out = ["<p>MuJoCo's contact against closed forms, independent of the controller, with each "
           "scenario's contact settings, on a uniform solid ball (I = 2/5 m r²) of the scenario's "
           "radius and mass, on the plain floor (without any patches, obstacles, bumps or height field: the "
           "closed forms are for a plane of one friction). Each check states its tolerance and why: the "
           "soft contact lets the "
           "ball rest slightly inside the floor, so it rolls on a lever shorter by half the "
           "penetration (relative errors of a few 1e-4; 1e-3 allowed); the time to start rolling "
           "is limited by the contact's time constant solref[0] (MuJoCo's convex contact, asked to "
           "stop a fast slip within that time, raises the normal force above m g and the ball "
           "hops), which is its tolerance.</p>"]
    for n, rows in a["contact_checks"].items():
        body, classes = [], []
        for r in rows:
            err = (num(r["error"], r["unit"]) if r.get("absolute") else f"{r['relative_error']:.2e}")
            tol = (num(r["tolerance"], r["unit"]) if r.get("absolute") else f"{r['tolerance']:.0e} relative")
            holds = r.get("holds")
            body.append([esc(r["name"]), esc(r["quantity"]), esc(r["formula"]),
                         num(r["predicted"], r["unit"]), num(r["measured"], r["unit"]), err, tol,
                         "✔ within" if holds else "✘ outside", esc(r.get("why", ""))])
            classes.append([""] * 7 + ["ok" if holds else "bad", ""])
        out += [f"<h3>{esc(n)}</h3>", table(
            ["check", "quantity", "closed form", "predicted", "measured", "error", "tolerance", "verdict",
             "why this tolerance"], body, classes)]
    return "".join(out)


def run_info(a: dict[str, Any]) -> str:
    """The versions, the simulation's wall time and the runs that failed."""
    rows = [[esc(k), esc(v)] for k, v in a["versions"].items()]
    rows.append(["simulation wall time", num(a["simulation_wall_time_s"], "s")])
    text = table(["", ""], rows)
    if a["failures"]:
        text += "<p><b>Failed runs</b> (partial trajectories kept under runs/):</p>" + table(
            ["run", "error"], [[esc(f["key"]), esc(f["error"])] for f in a["failures"]])
    text += ("<p>Every number on this page is in <code>metrics.json</code>; every run's "
             "trajectory is under <code>runs/</code>; <code>spherebot-mj report DIR</code> "
             "rebuilds this page from them without simulating.</p>")
    return text
