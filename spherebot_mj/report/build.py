"""Build ``DIR/report.html``, ``DIR/metrics.json`` and ``DIR/figures/*.png`` from stored runs."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from ..sim.run import MODELS
from ..sim.trajectory import write_json
from ..validation import analysis
from ..video import palette
from . import belief as belief_report
from . import figures as fg
from . import floor as floor_report
from .page import (
    CSS,
    MODEL_NAMES,
    end_state,
    esc,
    explain_line_of_sight,
    findings,
    img,
    laws_note,
    laws_table,
    lyapunov_rows,
    num,
    summary,
    table,
)


def build(out: Path, *, jobs: int = 1) -> dict[str, Any]:
    """Analyze the stored runs of ``out`` and write the report; returns the analysis.
    ``jobs``: figures drawn at once (processes); the page and its data do not depend on it."""
    start = time.perf_counter()
    manifest, T = loaded = analysis.load(out)  # every trajectory read once
    a = analysis.analyze(out, loaded)
    figdir = out / "figures"
    figdir.mkdir(exist_ok=True)
    scen = {d["name"]: d for d in manifest["scenarios"]}
    rel = lambda p: str(p.relative_to(out))  # noqa: E731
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
    figures: dict[str, list[tuple[str, str, tuple[Any, ...]]]] = {}  # drawn after the page is laid out

    def draw(n: str, kind: str, path: Path, *args: Any) -> Path:
        figures.setdefault(n, []).append((kind, str(path), args))
        return path
    if (len(set(a["laws"].values())) > 1 or "paper" not in a["laws"].values()) and any(main_runs.values()):
        body += ["<h2>The laws side by side</h2>", laws_table(a),
                 img(rel(draw("*", "laws_tilt", figdir / "laws-tilt.png",
                              [n for n, r in main_runs.items() if r], a["laws"])), "tilt under each law"),
                 laws_note(a)]
    body += ["<h2>Summary</h2>", summary(a), findings(a)]
    q1, q2, q3, q4 = [], [], [], []
    for n in a["scenarios"]:
        runs = shown[n]
        checks = scen[n]["checks"]
        tol = {"position": checks["position_tolerance"], "spin": checks["spin_tolerance"]}
        paper_law = a["laws"][n] == "paper"
        direction = next((tr.scenario.los_direction for tr in runs.values()), checks["line_of_sight"])
        failed = [f for f in a["failures"] if f["key"].startswith(f"{n}/")]
        if failed:
            q1 += [f"<h3>{esc(n)} <small>(law {esc(a['laws'][n])})</small></h3>",
                   '<div class="note"><p><b>Runs that stopped</b> (their claims are not met; the figures '
                   "draw them up to where they stopped):</p><ul>"
                   + "".join(f"<li>{esc(f['key'].split('/', 1)[1])}: {esc(f['error'])}</li>"
                             for f in failed)
                   + "</ul></div>"]
        if runs:
            q1 += [] if failed else [f"<h3>{esc(n)} <small>(law {esc(a['laws'][n])})</small></h3>"]
            q1 += [_video_html(out, n),
                   img(rel(draw(n, "attitude_response", figdir / f"{n}-attitude.png")), "attitude"),
                   img(rel(draw(n, "xy_path", figdir / f"{n}-xy.png")), "xy path"),
                   img(rel(draw(n, "errors", figdir / f"{n}-errors.png", tol)), "errors"),
                   img(rel(draw(n, "line_of_sight", figdir / f"{n}-los.png", direction,
                                checks["los_tolerance_deg"])), "line of sight"),
                   explain_line_of_sight(a, n) if paper_law else end_state(a, n)]
            if paper_law:
                q1 += [img(rel(draw(n, "lyapunov", figdir / f"{n}-lyapunov.png")), "V(t)"),
                       lyapunov_rows(a, n)]
            q1.append(img(rel(draw(n, "torques", figdir / f"{n}-torques.png")), "torques"))
        q2 += [f"<h3>{esc(n)}</h3>", _no_slip_html(a["no_slip"][n])]
        if "mujoco" in runs:
            q2.append(img(rel(draw(n, "contact", figdir / f"{n}-contact.png", scen[n]["contact"]["friction"],
                                   checks["slip_tolerance"])), "contact"))
        q3 += [f"<h3>{esc(n)}</h3>", _differences_html(a["differences"].get(n, {}))]
        if len(runs) > 1:
            q3.append(img(rel(draw(n, "differences", figdir / f"{n}-differences.png")), "gaps"))
        if n in a["mass_study"]:
            q3 += [f"<h4>Mass study ({esc(n)})</h4>", _mass_html(a["mass_study"][n]),
                   img(rel(draw(n, "mass_study", figdir / f"{n}-mass.png", a["mass_study"][n])), "mass")]
        if n in a["numerics"]:
            q4 += [f"<h3>{esc(n)}</h3>", _numerics_html(a["numerics"][n])]
            if a["numerics"][n]["reference"] is not None:
                q4.append(img(rel(draw(n, "numerics", figdir / f"{n}-numerics.png", a["numerics"][n])),
                              "numerics"))
    qw = []
    for n in a["scenarios"]:
        if n in a["wheels"]:
            qw += [f"<h3>{esc(n)} <small>(law {esc(a['laws'][n])})</small></h3>", _wheels_html(a, n, scen[n])]
            if shown[n]:
                qw.append(img(rel(draw(n, "wheels", figdir / f"{n}-wheels.png")), "wheels"))
    qs = []
    for n in a["scenarios"]:
        if n in a.get("slope", {}):
            qs += [f"<h3>{esc(n)} <small>(law {esc(a['laws'][n])})</small></h3>", _slope_html(a["slope"][n])]
            if shown[n]:
                qs.append(img(rel(draw(n, "xy_path", figdir / f"{n}-xy.png")), "xy path"))
    qf = []
    for n in a["scenarios"]:
        if n in a.get("floor", {}):
            qf += [f"<h3>{esc(n)} <small>(law {esc(a['laws'][n])})</small></h3>",
                   floor_report.html(a["floor"][n])]
            if shown[n]:
                qf.append(img(rel(draw(n, "xy_path", figdir / f"{n}-xy.png")), "xy path"))
    qb = []
    for n in a["scenarios"]:
        b = a["runs"][n].get("mujoco", {}).get("belief")
        if b is not None:
            qb += [f"<h3>{esc(n)} <small>(law {esc(a['laws'][n])})</small></h3>",
                   belief_report.html(n, b, scen[n]["sensing"]),
                   img(rel(draw(n, "belief", figdir / f"{n}-belief.png")), "belief")]
    sections = [("Do the laws' claims hold?", q1)]
    if qw:
        sections.append(("Can real wheels make the torque?", [_WHEELS_LEAD, *qw]))
    if qs:
        sections.append(("On a slope: what do the claims become?", [_SLOPE_LEAD, *qs]))
    if qf:
        sections.append(("On real ground: patches, obstacles and bumps", [floor_report.LEAD, *qf]))
    if qb:
        sections.append(("What the robot believes", [belief_report.LEAD, *qb]))
    sections += [("Does the no-slip assumption hold under contact physics?", q2),
                 ("Is the controller robust under real contact, and where do the models part?",
                  [*q3, _robustness_html(out)]),
                 ("Are the numerics converged?", q4),
                 ("Is the contact model trustworthy?", [_contact_checks_html(a)])]
    for i, (title, part) in enumerate(sections, 1):
        body += [f"<h2>{i}. {title}</h2>", *part]
    body += ["<h2>Run information</h2>", _info_html(a)]
    _draw_all(out, figures, shown, jobs)
    page = (f"<!doctype html><html><head><meta charset='utf-8'><title>spherebot-mj validation</title>"
            f"<style>{CSS}</style></head><body>{''.join(body)}</body></html>")
    (out / "report.html").write_text(page, encoding="utf-8")
    a["report_wall_time_s"] = time.perf_counter() - start
    write_json(out / "metrics.json", a)
    return a


MASS_OR_NUMERICS = ("mass_study", "numerics")  # figures drawn from the analysis, not from runs


def _draw(kind: str, path: str, args: tuple[Any, ...], n: str, runs: dict[str, Any]) -> None:
    """One figure of scenario ``n`` (``runs``: its runs by model; for the laws' figure, by
    scenario) at ``path``."""
    fn = getattr(fg, kind)
    if kind == "laws_tilt":
        fn(runs, args[1], Path(path))
    elif kind in MASS_OR_NUMERICS:
        fn(args[0], n, Path(path))
    else:
        fn(runs, n, Path(path), *args)


def _draw_group(out: Path, n: str, jobs_: list[tuple[str, str, tuple[Any, ...]]]) -> None:
    """A worker's share: the figures of one scenario (or the laws' figure, ``n`` = "*"), from
    the runs it reads itself."""
    if n == "*":
        runs = {m: _shown(out, m) for m in jobs_[0][2][0]}
    else:
        runs = _shown(out, n)
    for kind, path, args in jobs_:
        _draw(kind, path, args, n, runs)


def _shown(out: Path, n: str) -> dict[str, Any]:
    """The main runs of scenario ``n`` as the report draws them: those that ran, and those that
    stopped (their partial trajectories)."""
    import json

    from ..sim.trajectory import Trajectory

    manifest = json.loads((out / analysis.MANIFEST).read_text())
    stopped = analysis.partials(out, manifest)
    runs = {}
    for r in manifest["runs"]:
        if r["key"].startswith(f"{n}/main/"):
            if r["status"] == "ok":
                runs[r["model"]] = Trajectory.load(out / r["file"])
            elif r["key"] in stopped:
                runs[r["model"]] = stopped[r["key"]]
    return runs


def _draw_all(out: Path, figures: dict[str, list[tuple[str, str, tuple[Any, ...]]]],
              shown: dict[str, dict[str, Any]], jobs: int) -> None:
    """Every figure the page references: here, from the runs already read (``jobs`` 1), or in
    ``jobs`` worker processes, a scenario each (matplotlib draws on one core)."""
    if jobs <= 1 or len(figures) <= 1:
        for n, group in figures.items():
            runs = {m: shown[m] for m in group[0][2][0]} if n == "*" else shown[n]
            for kind, path, args in group:
                _draw(kind, path, args, n, runs)
        return
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ..validation.workers import capped

    with ProcessPoolExecutor(max_workers=capped(jobs, len(figures)),
                             mp_context=multiprocessing.get_context("spawn")) as pool:
        for f in [pool.submit(_draw_group, out, n, group) for n, group in figures.items()]:
            f.result()


_WHEELS_LEAD = (
    "<p>A built robot makes its torque with motors inside the shell that push against reaction wheels. "
    "Those torques are internal: the angular momentum about the contact point stays constant in space "
    "whatever the motors do (gravity and the contact force act through the contact point), so every bit "
    "of momentum the shell needs to roll or to spin, the wheels must hold, within their top speed; and "
    "the motors' torque falls linearly to nothing at their no-load speed (back-EMF). Each wheel below is "
    "drawn against its limits; the table says how much of them the law used, and what the momentum "
    "bookkeeping says the wheels must hold at the end.</p>")


def _pair(w: dict[str, Any], key: str) -> str:
    """An energy, each motor alone, and (in brackets) from a shared supply."""
    return f'{num(w.get(key), "J")} ({num(w.get(key + "_shared_bus"), "J")})'


def _wheels_html(a: dict[str, Any], n: str, scen: dict[str, Any]) -> str:
    """The wheels of one scenario: their summary per model and the end state's bookkeeping."""
    wh = scen.get("wheels", {})
    rows, classes = [], []
    for m in MODELS:
        run = a["runs"].get(n, {}).get(m)
        if run is None or not run.get("wheels"):
            continue
        w = run["wheels"]
        c = w.get("checks", {})
        lim = c.get("within_limits", {})
        sat = c.get("saturation", {})
        held = lim.get("holds") and sat.get("holds", True)
        peak = f"{num(w['peak_wheel_speed'], 'rad/s')} ({w['peak_speed_fraction']:.0%})"
        tail = w.get("saturated_tail_fraction")
        rows.append([MODEL_NAMES[m], peak,
                     f"{w['saturated_fraction']:.1%}" + ("" if tail is None else f" ({tail:.0%})"),
                     num(w["peak_motor_torque"], "N m"),
                     _pair(w, "electrical_energy"), num(w.get("peak_electrical_power"), "W"),
                     _pair(w, "mechanical_work"),
                     num(c.get("momentum", {}).get("value"), "N m s"),
                     num(c.get("energy", {}).get("value"), "J"),
                     "✔" if held else "✘"])
        classes.append([""] * 9 + ["ok" if held else "bad"])
    text = (f"<p>Wheels: {len(wh.get('axes', []))} on the axes {esc(wh.get('axes'))}, axial inertia "
            f"{num(wh.get('inertia', [None])[0], 'kg m²')}, motors of {num(wh.get('max_torque'), 'N m')} "
            f"stall torque and {num(wh.get('max_speed'), 'rad/s')} no-load speed; the gyroscopic "
            f"compensation {'on' if wh.get('gyroscopic_compensation', True) else 'off'}.</p>")
    text += table(["model", "peak wheel speed (of no-load)", "time with a motor at its limit (last quarter)",
                   "peak motor torque", "electrical energy from the supply (shared supply)",
                   "peak electrical power", "mechanical work (shared supply)", "momentum drift",
                   "energy balance residual", "within limits"], rows, classes)
    text += ("<p>Electrical energy: what the motors' supply delivers, V i = q W + q² W0 / T_s a motor "
             "(the mechanical power and the windings' copper loss, from the DC motor's stall torque T_s and "
             "no-load speed W0), each motor's positive part (no regeneration; in brackets, a supply shared "
             "by the motors, a braking one feeding the others), integrated on the sample grid. The "
             "mechanical work (the motors' q W alone) is not what a battery must hold. Within limits: "
             "below 95 % of the no-load speed, and the motors at their limit in at most half of the run's "
             "last quarter.</p>")
    books = a["wheels"].get(n, {})
    items = []
    for m, b in books.items():
        up = ", ".join(f"{v:+.3f}" for v in b["final_up_axis"])
        held = ", ".join(f"{v:+.3f}" for v in b["final_momentum"])
        pred = ", ".join(f"{v:+.3f}" for v in b["predicted_momentum"])
        speeds = ", ".join(f"{v:+.1f}" for v in b["final_wheel_speed"])
        items.append(f"<li>{MODEL_NAMES[m]}: the body axis up at the end is ({up}); the wheels hold "
                     f"h = ({held}) N m s (wheel speeds {speeds} rad/s), the bookkeeping says ({pred}): "
                     f"{num(b['bookkeeping_gap'], 'N m s')} apart.</li>")
    law = a["laws"].get(n, "")
    why = ("the paper's law ends spinning at 1 rad/s about the vertical with whichever body axis its "
           "transient left up, so the wheels end holding the spin's momentum along that axis, "
           "h = −I_c n, split among the wheels by the direction n: a different set of wheel speeds for "
           "every start" if law == "paper" else
           "spinning at s about Z_b up, the wheels end holding h = −I_c3 s e3: the z wheel alone, at "
           "−(I_c3 / I_a + 1) s relative to the shell" if law.startswith("los") else
           "the momentum about the contact point is what it was at the start, so the wheels hold "
           "what the shell does not")
    return text + f"<p>At the end of the run {esc(why)}.</p><ul>{''.join(items)}</ul>"


_SLOPE_LEAD = (
    "<p>The paper's model, its kinematics and its proof are for level ground. On a slope of angle α a "
    "ball at rest with its centre fixed can only spin about the surface normal (no-slip), so the claimed "
    "spin about the vertical cannot be reached (it misses by at least |s| sin α), and a spin about the "
    "body's line of sight puts that axis along the normal, α from the vertical. Holding still takes a "
    "moment m g r sin α about the contact point, which a law without integral action pays with a "
    "position error, and friction μ ≥ tan α. The idealized rolling model and MuJoCo both roll on the "
    "slope; the paper's model does not know it (it runs as on level ground). The claims are measured "
    "below, not required.</p>")


def _slope_html(sl: dict[str, Any]) -> str:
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


def _robustness_html(out: Path) -> str:
    """A summary of the built-in robustness sweep, when validate ran it (DIR/robustness/)."""
    folder = out / "robustness"
    if not (folder / "results.csv").exists():
        return ""
    from . import sweep as sweep_report

    page = sweep_report.build(folder)
    cols = sweep_report.load_table(folder / "results.csv")
    n, k = len(cols["run"]), int(cols["converged"].sum())
    lo, hi = sweep_report.wilson(k, n)
    text = (f"<h3>Robustness sweep</h3><p>{n} MuJoCo runs of the built-in <code>robustness</code> "
            f"sweep (friction, mass, random attitude and start; see "
            f"<a href='{page.relative_to(out)}'>its report</a>): {k} converged ({k / n:.0%}, "
            f"95 % interval {lo:.0%} – {hi:.0%}), {int(cols['diverged'].sum())} diverged, "
            f"{int(cols['slip_free'].sum())} slip-free.</p>")
    heat = folder / "figures" / "heatmaps.png"
    if heat.exists():
        text += img(str(heat.relative_to(out)), "robustness heatmaps")
    return text


def _video_html(out: Path, n: str) -> str:
    mp4 = out / "videos" / f"{n}.mp4"
    if not mp4.exists():
        return ""
    poster = mp4.with_suffix(".png")
    attrs = f' poster="videos/{esc(poster.name)}"' if poster.exists() else ""
    return (f'<video controls muted loop preload="metadata" width="480"{attrs} '
            f'src="videos/{esc(mp4.name)}"></video>'
            f"<p><small>{esc(_video_caption(_believes(out, n)))}</small></p>")


def _believes(out: Path, n: str) -> bool:
    """Whether the stored MuJoCo run of ``n`` recorded the robot's belief (its video's ghost)."""
    import json

    meta = out / "runs" / n / "main" / "mujoco.json"
    try:
        return "belief_position" in json.loads(meta.read_text()).get("units", {})
    except (OSError, ValueError, AttributeError):
        return False


def _video_caption(belief: bool = False) -> str:
    text = palette.caption("the robot's belief (its estimate of its centre and attitude)" if belief
                           else "the paper's model")
    return f"MuJoCo run, 4× speed. {text[0].upper()}{text[1:]}"


def _no_slip_html(ns: dict[str, Any]) -> str:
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


def _differences_html(d: dict[str, Any]) -> str:
    rows = [[esc(k.replace("-", " vs ")), num(v["max_position"], "m"),
             num(v["max_attitude_deg"], "deg"), num(v["max_angular_velocity"], "rad/s")]
            for k, v in d.items()]
    return table(["pair", "max position gap", "max attitude gap", "max angular velocity gap"], rows)


def _mass_html(rows: list[dict[str, Any]]) -> str:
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


def _numerics_html(study: dict[str, Any]) -> str:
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


def _contact_checks_html(a: dict[str, Any]) -> str:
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


def _info_html(a: dict[str, Any]) -> str:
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

