"""Build ``DIR/report.html``, ``DIR/metrics.json`` and ``DIR/figures/*.png`` from stored runs:
the page laid out section by section, its figures planned, then drawn (:mod:`.schedule`)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ..sim.run import MODELS
from ..sim.trajectory import write_json
from ..validation import analysis
from . import belief as belief_report
from . import floor as floor_report
from . import fragments as fr
from . import slope as slope_report
from . import wheels as wheels_report
from .page import (
    CSS,
    end_state,
    esc,
    explain_line_of_sight,
    findings,
    img,
    laws_note,
    laws_table,
    lyapunov_rows,
    summary,
)
from .schedule import LAWS, Plan, draw_all


def build(out: Path, *, jobs: int = 1) -> dict[str, Any]:
    """Analyze the stored runs of ``out`` and write the report; returns the analysis.
    ``jobs``: figures drawn at once (processes); the page and its data do not depend on it."""
    start = time.perf_counter()
    manifest, T = loaded = analysis.load(out)  # every trajectory read once
    a = analysis.analyze(out, loaded)
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    scen = {d["name"]: d for d in manifest["scenarios"]}
    body = ["<h1>spherebot-mj validation report</h1>",
            "<p>Do the claims of Kosaraju et al.'s feedforward PD geometric controller for the "
            "spherical robot hold under contact physics, and does a law built to meet them do so? "
            "Three models of the same robot and controller: the <b>paper model</b> (no torque from "
            "the ground), the exact <b>rolling model</b> (rolling without slip, mass m at the centre) "
            "and <b>MuJoCo</b> (soft contact, the controller in <code>mjcb_control</code>).</p>"]
    main_runs = {n: {m: T[f"{n}/main/{m}"] for m in MODELS if f"{n}/main/{m}" in T} for n in a["scenarios"]}
    stopped = analysis.partials(out, manifest)  # failed runs, drawn up to where they stopped
    shown = {n: {m: T.get(f"{n}/main/{m}") or stopped[f"{n}/main/{m}"] for m in MODELS
                 if f"{n}/main/{m}" in T or f"{n}/main/{m}" in stopped} for n in a["scenarios"]}
    plan = Plan()  # the figures, drawn after the page is laid out

    def fig(n: str, kind: str, name: str, alt: str, *args: Any) -> str:
        """The page's image of figure ``kind`` of ``n`` (figures/NAME.png), planned."""
        return img(str(plan.add(n, kind, figdir / f"{name}.png", *args).relative_to(out)), alt)
    if (len(set(a["laws"].values())) > 1 or "paper" not in a["laws"].values()) and any(main_runs.values()):
        body += ["<h2>The laws side by side</h2>", laws_table(a),
                 fig(LAWS, "laws_tilt", "laws-tilt", "tilt under each law",
                     [n for n, r in main_runs.items() if r], a["laws"]),
                 laws_note(a)]
    body += ["<h2>Summary</h2>", summary(a), findings(a)]
    claims: list[str] = []  # do the laws' claims hold?
    no_slip: list[str] = []  # does no-slip hold under contact?
    gaps: list[str] = []  # where do the models part (their gaps, the mass study)?
    numerics: list[str] = []  # are the numerics converged?
    for n in a["scenarios"]:
        runs = shown[n]
        checks = scen[n]["checks"]
        tol = {"position": checks["position_tolerance"], "spin": checks["spin_tolerance"]}
        paper_law = a["laws"][n] == "paper"
        direction = next((tr.scenario.los_direction for tr in runs.values()), checks["line_of_sight"])
        failed = [f for f in a["failures"] if f["key"].startswith(f"{n}/")]
        if failed or runs:
            claims.append(_heading(a, n))
        if failed:
            claims.append('<div class="note"><p><b>Runs that stopped</b> (their claims are not met; the '
                          "figures draw them up to where they stopped):</p><ul>"
                          + "".join(f"<li>{esc(f['key'].split('/', 1)[1])}: {esc(f['error'])}</li>"
                                    for f in failed)
                          + "</ul></div>")
        if runs:
            claims += [fr.video(out, n),
                       fig(n, "attitude_response", f"{n}-attitude", "attitude"),
                       fig(n, "xy_path", f"{n}-xy", "xy path"),
                       fig(n, "errors", f"{n}-errors", "errors", tol),
                       fig(n, "line_of_sight", f"{n}-los", "line of sight", direction,
                           checks["los_tolerance_deg"]),
                       explain_line_of_sight(a, n) if paper_law else end_state(a, n)]
            if paper_law:
                claims += [fig(n, "lyapunov", f"{n}-lyapunov", "V(t)"), lyapunov_rows(a, n)]
            claims.append(fig(n, "torques", f"{n}-torques", "torques"))
        no_slip += [f"<h3>{esc(n)}</h3>", fr.no_slip(a["no_slip"][n])]
        if "mujoco" in runs:
            no_slip.append(fig(n, "contact", f"{n}-contact", "contact", scen[n]["contact"]["friction"],
                               checks["slip_tolerance"]))
        gaps += [f"<h3>{esc(n)}</h3>", fr.differences(a["differences"].get(n, {}))]
        if len(runs) > 1:
            gaps.append(fig(n, "differences", f"{n}-differences", "gaps"))
        if n in a["mass_study"]:
            gaps += [f"<h4>Mass study ({esc(n)})</h4>", fr.mass_study(a["mass_study"][n]),
                     fig(n, "mass_study", f"{n}-mass", "mass", a["mass_study"][n])]
        if n in a["numerics"]:
            numerics += [f"<h3>{esc(n)}</h3>", fr.numerics(a["numerics"][n])]
            if a["numerics"][n]["reference"] is not None:
                numerics.append(fig(n, "numerics", f"{n}-numerics", "numerics", a["numerics"][n]))
    wheels, slope, floor, belief = [], [], [], []  # the sections of the scenarios that have them
    for n in a["scenarios"]:
        if n in a["wheels"]:
            wheels += [_heading(a, n), wheels_report.html(a, n, scen[n])]
            if shown[n]:
                wheels.append(fig(n, "wheels", f"{n}-wheels", "wheels"))
        if n in a.get("slope", {}):
            slope += [_heading(a, n), slope_report.html(a["slope"][n])]
            if shown[n]:
                slope.append(fig(n, "xy_path", f"{n}-xy", "xy path"))
        if n in a.get("floor", {}):
            floor += [_heading(a, n), floor_report.html(a["floor"][n])]
            if shown[n]:
                floor.append(fig(n, "xy_path", f"{n}-xy", "xy path"))
        b = a["runs"][n].get("mujoco", {}).get("belief")
        if b is not None:
            belief += [_heading(a, n), belief_report.html(n, b, scen[n]["sensing"]),
                       fig(n, "belief", f"{n}-belief", "belief")]
    sections = [("Do the laws' claims hold?", claims)]
    for title, lead, part in (("Can real wheels make the torque?", wheels_report.LEAD, wheels),
                              ("On a slope: what do the claims become?", slope_report.LEAD, slope),
                              ("On real ground: patches, obstacles and bumps", floor_report.LEAD, floor),
                              ("What the robot believes", belief_report.LEAD, belief)):
        if part:
            sections.append((title, [lead, *part]))
    sections += [("Does the no-slip assumption hold under contact physics?", no_slip),
                 ("Is the controller robust under real contact, and where do the models part?",
                  [*gaps, fr.robustness(out)]),
                 ("Are the numerics converged?", numerics),
                 ("Is the contact model trustworthy?", [fr.contact_checks(a)])]
    for i, (title, part) in enumerate(sections, 1):
        body += [f"<h2>{i}. {title}</h2>", *part]
    body += ["<h2>Run information</h2>", fr.run_info(a)]
    draw_all(out, plan, shown, jobs)
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>spherebot-mj validation</title>"
            f"<style>{CSS}</style></head><body>{''.join(body)}</body></html>")
    (out / "report.html").write_text(page, encoding="utf-8")
    a["report_wall_time_s"] = time.perf_counter() - start
    write_json(out / "metrics.json", a)
    return a


def _heading(a: dict[str, Any], n: str) -> str:
    """A scenario's heading in the sections that name its law."""
    return f"<h3>{esc(n)} <small>(law {esc(a['laws'][n])})</small></h3>"
