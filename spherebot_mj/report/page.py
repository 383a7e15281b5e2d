"""The HTML page of the validation report: a summary verdict table, then one section per question.

Self-contained apart from its PNG figures, referenced by relative path, so the page
works opened from disk, offline.
"""

from __future__ import annotations

import html
from typing import Any

from ..sim.run import MODELS

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.7em}h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.8em 0;font-size:.92em}
td,th{border:1px solid #ccc;padding:.3em .6em;text-align:left;vertical-align:top}
th{background:#f4f4f4}.ok{background:#e5f5e5}.bad{background:#fbe3e3}.info{background:#fff6da}
.req{font-size:.75em;color:#555;text-transform:uppercase;letter-spacing:.05em}
img{max-width:100%;border:1px solid #eee;margin:.4em 0}
.note{background:#f7f7fb;border-left:4px solid #88a;padding:.5em 1em}
code{background:#f2f2f2;padding:0 .2em}
"""


MODEL_NAMES = {"paper": "paper model", "rolling": "rolling model", "mujoco": "MuJoCo"}
CHECK_NAMES = {"no_warnings": "no warnings or divergence", "wheels": "wheels within their limits",
               "momentum": "momentum about the contact point kept", "energy": "energy balance",
               "feasible": "the start within the wheels' reach (predicted before the run)",
               "contact_physical": "contact physical (no artefact)"}
CLAIM_NAMES = {"position": "(a) position → origin", "spin": "(b) spin R ω → s e3",
               "line_of_sight": "(c) line of sight"}


def esc(x: Any) -> str:
    return html.escape(str(x))


def num(x: Any, unit: str = "") -> str:
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, float)):
        s = f"{x:.3g}" if abs(x) < 1e4 else f"{x:.3e}"
        return f"{s} {unit}".strip()
    return esc(x)


def img(src: str, alt: str) -> str:
    return f'<img src="{esc(src)}" alt="{esc(alt)}">'


def table(headers: list[str], rows: list[list[str]], classes: list[list[str]] | None = None) -> str:
    head = "".join(f"<th>{h}</th>" for h in headers)
    body = []
    for i, r in enumerate(rows):
        cls = classes[i] if classes else [""] * len(r)
        body.append("<tr>" + "".join(
            f'<td class="{c}">{v}</td>' if c else f"<td>{v}</td>" for v, c in zip(r, cls)) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def verdict_cell(c: dict[str, Any] | None) -> tuple[str, str]:
    if c is None:
        return "–", ""
    if c.get("value") is None:
        return "✘ not evaluated" + (' <span class="req">required</span>' if c["required"] else ""), "bad"
    mark = "✔ holds" if c["holds"] else "✘ fails"
    cmp = "≤" if c["holds"] else ">"
    text = f"{mark}<br>{num(c['value'], c['unit'])} {cmp} {num(c['tolerance'], c['unit'])}"
    if c.get("required"):
        text += ' <span class="req">required</span>'
    cls = "ok" if c["holds"] else ("bad" if c.get("required") else "info")
    return text, cls


def summary(a: dict[str, Any]) -> str:
    rows, classes = [], []
    for n in a["scenarios"]:
        for claim in ("position", "spin", "line_of_sight"):
            cells = []
            for m in MODELS:
                text, cls = verdict_cell(next((c for c in a["claims"] if c["scenario"] == n
                                               and c["model"] == m and c["claim"] == claim), None))
                run = a["runs"].get(n, {}).get(m)
                if claim == "line_of_sight" and run:
                    down = "r3 = -e3" in next(c["statement"] for c in a["claims"]
                                              if c["scenario"] == n and c["claim"] == claim)
                    text += (f"<br><small>ends at tilt {run['final']['los_tilt_deg']:.1f}°; "
                             f"claimed {180 if down else 0}°</small>")
                cells.append((text, cls))
            rows.append([esc(n), CLAIM_NAMES[claim]] + [c[0] for c in cells])
            classes.append(["", ""] + [c[1] for c in cells])
        for check, label in CHECK_NAMES.items():
            found = {m: next((c for c in a["checks"] if c["scenario"] == n and c["model"] == m
                              and c["check"] == check), None) for m in MODELS}
            if not any(found.values()):
                continue
            cells = []
            for m in MODELS:
                ch = found[m]
                if ch is None:
                    cells.append(("–", ""))
                    continue
                ok_text = "✔ ran clean" if check == "no_warnings" else "✔ " + esc(ch["detail"][:160])
                t = ok_text if ch["holds"] else "✘ " + esc(ch["detail"][:200])
                if ch["required"]:
                    t += ' <span class="req">required</span>'
                cells.append((t, "ok" if ch["holds"] else ("bad" if ch["required"] else "info")))
            rows.append([esc(n), label] + [c[0] for c in cells])
            classes.append(["", ""] + [c[1] for c in cells])
        ns = a["no_slip"].get(n, {})
        rows.append([esc(n), "no-slip under contact", "–", "–",
                     ("✔ " if ns.get("holds") else "✘ ") + esc(ns.get("verdict", ""))])
        classes.append(["", "", "", "", "ok" if ns.get("holds") else "info"])
        law = next((c for c in a["checks"] if c["scenario"] == n and c["check"] == "law_answered"), None)
        if law is not None and not law["holds"]:
            rows.append([esc(n), "the law answered in every run",
                         f'✘ {esc(law["detail"][:300])} <span class="req">required</span>', "", ""])
            classes.append(["", "", "bad", "", ""])
    verdict = ("<p><b>Every required check passed</b> (exit status 0).</p>" if a["passed"] else
               "<p><b>A required check failed</b> (exit status 1).</p>")
    return verdict + table(["scenario", "check", *[MODEL_NAMES[m] for m in MODELS]], rows, classes)


def _claim(a: dict[str, Any], n: str, m: str, claim: str) -> dict[str, Any] | None:
    return next((c for c in a["claims"] if c["scenario"] == n and c["model"] == m and c["claim"] == claim),
                None)


def laws_table(a: dict[str, Any]) -> str:
    """One row per scenario and model: the law, where the run ends, and what it took."""
    rows, classes = [], []
    for n in a["scenarios"]:
        for m in MODELS:
            run = a["runs"].get(n, {}).get(m)
            if run is None:
                continue
            los = _claim(a, n, m, "line_of_sight")
            held = [c for c in ("position", "spin", "line_of_sight")
                    if (x := _claim(a, n, m, c)) and x["holds"]]
            f = run["final"]
            fu = (run.get("contact") or {}).get("max_friction_utilization")
            mu = run.get("max_mu_required")
            grip = (f"{fu:.2f} of μ" if fu is not None else f"μ needed {mu:.2f}" if mu is not None else "–")
            rows.append([esc(n), esc(a["laws"][n]), MODEL_NAMES[m], f"{f['los_tilt_deg']:.3g}°",
                         num(f["position_error"], "m"), num(f["spin_error"], "rad/s"),
                         num(run.get("max_torque"), "N m"), grip,
                         ", ".join(held) if held else "none"])
            classes.append([""] * 8 + ["ok" if los and los["holds"] else "bad"])
    return table(["scenario", "law", "model", "final tilt", "final position error", "final spin error",
                  "peak |τ|", "peak friction use", "claims that hold"], rows, classes)


def laws_note(a: dict[str, Any]) -> str:
    """What the table shows, in words, from the numbers."""
    by_law: dict[str, list[dict[str, Any]]] = {}
    for c in a["claims"]:
        if c["claim"] == "line_of_sight" and c["value"] is not None:
            by_law.setdefault(a["laws"][c["scenario"]], []).append(c)
    items = []
    for law, cs in by_law.items():
        items.append(law_sentence(law, sum(c["holds"] for c in cs), len(cs),
                                  min(c["final"] for c in cs), max(c["final"] for c in cs)))
    if "los" not in by_law:
        return "<ul>" + "".join(f"<li>{i}</li>" for i in items) + "</ul>"
    return ("<ul>" + "".join(f"<li>{i}</li>" for i in items) + "</ul>"
            '<div class="note"><p><b>Why the paper\'s law cannot, and how <code>los</code> does.</b> The '
            "paper's proof ends in the set {x = y = 0, ω = Rᵀe3}, which fixes the position and the spin "
            "about the world vertical but not which body axis points up; no smooth static feedback "
            "stabilizes position and full attitude together (Brockett). The <code>los</code> law spins the "
            "ball about its own line of sight Z_b at s rad/s: at rest with the centre fixed the world "
            "angular velocity must be vertical, so a spin about Z_b forces Z_b vertical. Linearized, "
            "P' = U, A' = U + i s A (P the position, A the horizontal part of Z_b, U the commanded rolling "
            "rate), controllable when s ≠ 0; U = −k1 P − k2 A puts a double pole at −σ, and a computed "
            "torque on the rolling inertia M(n) = J + m r²(I − nnᵀ) tracks it.</p></div>")


def law_sentence(law: str, held: int, runs: int, lo: float, hi: float) -> str:
    """One law's line-of-sight record in words: in how many of its runs the claim holds."""
    every = "its one run" if runs == 1 else "both runs" if runs == 2 else f"all {runs} runs"
    if held == runs:
        how = f"meets the line-of-sight claim in {every}"
    elif held == 0:
        how = f"fails the line-of-sight claim in {every}"
    else:
        how = f"meets the line-of-sight claim in {held} of {runs} runs and fails it in {runs - held}"
    spread = f"{lo:.3g}°" if lo == hi else f"{lo:.3g}° to {hi:.3g}°"
    return f"Law <b>{esc(law)}</b> {how} (final error from the claimed direction {spread})."


def end_state(a: dict[str, Any], n: str) -> str:
    """Where each model's run of ``n`` ends (for laws other than the paper's)."""
    parts = []
    for m in MODELS:
        run = a["runs"].get(n, {}).get(m)
        if run is None:
            continue
        f = run["final"]
        los = ", ".join(f"{v:+.4f}" for v in f["line_of_sight"])
        w = ", ".join(f"{v:+.4f}" for v in f["spatial_angular_velocity"])
        settle = run["settling_time"]
        parts.append(f"<li>{MODEL_NAMES[m]}: ends at tilt {f['los_tilt_deg']:.2g}° with Z_b = ({los}), "
                     f"spatial ω = ({w}) rad/s, position error {f['position_error']:.1e} m; "
                     f"position and spin settled {'never' if settle is None else f'at {settle:.1f} s'}.</li>")
    return "<ul>" + "".join(parts) + "</ul>"


def findings(a: dict[str, Any]) -> str:
    """The answers in words, generated from the numbers, law by law."""
    items = []
    laws = a.get("laws", {})
    for law in dict.fromkeys(laws.values()):
        names = {n for n, x in laws.items() if x == law}
        for claim in ("position", "spin", "line_of_sight"):
            items += _claim_finding(law, [c for c in a["claims"] if c["claim"] == claim
                                          and c["scenario"] in names], claim)
    return _other_findings(a, items)


def _claim_finding(law: str, cs: list[dict[str, Any]], claim: str) -> list[str]:
    items = []
    if cs:
        held = [c for c in cs if c["holds"]]
        where = lambda group: ", ".join(sorted({f"{c['scenario']}/{c['model']}" for c in group}))  # noqa: E731
        who = f"Law {esc(law)}: claim {CLAIM_NAMES[claim]}"
        stopped = [c for c in cs if c["value"] is None]
        if len(stopped) == len(cs):
            items.append(f"{who} <b>is not met</b>: every run stopped before its end (see the runs "
                         "that stopped, below), so none could show it.")
        elif len(held) == len(cs):
            items.append(f"{who} <b>holds</b> in every scenario and model.")
        elif not held and stopped:
            items.append(f"{who} <b>fails</b> in every run that ran to its end, and "
                         f"{esc(where(stopped))} stopped before it.")
        elif not held:
            worst = min(c["value"] for c in cs)
            items.append(f"{who} <b>fails</b> in every scenario and model, the paper's own model "
                         f"included (the closest run stays {worst:.3g} {cs[0]['unit']} away, tolerance "
                         f"{cs[0]['tolerance']:g}).")
        else:
            items.append(f"{who} holds in {esc(where(held))} and "
                         f"<b>fails</b> in {esc(where([c for c in cs if not c['holds']]))}"
                         + (f" ({esc(where(stopped))} stopped before the end)." if stopped else "."))
    return items


def _other_findings(a: dict[str, Any], items: list[str]) -> str:
    for n, ns in a["no_slip"].items():
        need = ns.get("mu_required_max")
        items.append(f"{esc(n)}: {esc(ns.get('verdict', ''))}"
                     + (f"; the rolling model needs at most μ = {num(need)}." if need is not None else "."))
    for n, d in a["differences"].items():
        mr, mp = d.get("mujoco-rolling"), d.get("mujoco-paper")
        if mr and mp:
            items.append(f"{esc(n)}: MuJoCo stays within {num(mr['max_position'], 'm')} and "
                         f"{num(mr['max_attitude_deg'], '°')} of the rolling model, but up to "
                         f"{num(mp['max_position'], 'm')} and {num(mp['max_attitude_deg'], '°')} "
                         "from the paper's model, which omits the torque of the contact force.")
    for n, st in a["numerics"].items():
        if st["reference"] is None:
            items.append(f"{esc(n)}: every run of the numerics study stopped early; nothing to compare.")
        else:
            items.append(f"{esc(n)}: the verdicts "
                         f"{'do not depend' if st['verdicts_independent'] else 'DEPEND'} on the integrator "
                         "and timestep.")
    return "<h3>Findings</h3><ul>" + "".join(f"<li>{i}</li>" for i in items) + "</ul>"


def explain_line_of_sight(a: dict[str, Any], n: str) -> str:
    runs = a["runs"].get(n, {})
    parts = []
    for m in MODELS:
        if m not in runs:
            continue
        f = runs[m]["final"]
        los = ", ".join(f"{v:+.3f}" for v in f["line_of_sight"])
        w = ", ".join(f"{v:+.3f}" for v in f["angular_velocity"])
        parts.append(f"<li>{MODEL_NAMES[m]}: ends at tilt {f['los_tilt_deg']:.1f}° with Z_b = ({los}), "
                     f"body ω = ({w}) rad/s, spin error {f['spin_error']:.1e} rad/s, "
                     f"position error {f['position_error']:.1e} m.</li>")
    paper_claim = next((c for c in a["claims"] if c["scenario"] == n and c["model"] == "paper"
                        and c["claim"] == "line_of_sight"), None)
    lead = ""
    if paper_claim and paper_claim.get("value") is not None and not paper_claim["holds"]:
        lead = (f"<p><b>The line-of-sight claim fails even in the paper's own model</b>: "
                f"{esc(paper_claim['statement'])}, but the tilt over the last part of the run stays "
                f"{paper_claim['value']:.1f}° from it (tolerance {paper_claim['tolerance']:g}°).</p>")
    return lead + (
        '<div class="note"><p><b>Why.</b> The proof shows V = ½ eᵀJe + ½ kp (x² + y²), e = ω − Rᵀe3, '
        "never increases along the paper's model and, by LaSalle, that the state approaches "
        "E = {x = y = 0, ω = Rᵀe3}. E fixes the position and the <i>spatial</i> angular velocity "
        "Rω = e3, but not the attitude: every R spinning at 1 rad/s about the world vertical is in E, "
        "whichever body axis points up, and the feedforward term cancels the gyroscopic torque there "
        "so each is an equilibrium. Nothing in V involves the tilt of Z_b, so the run stops "
        "wherever its transient leaves it. Where each run ends in E:</p><ul>"
        + "".join(parts) + "</ul></div>"
    )


def lyapunov_rows(a: dict[str, Any], n: str) -> str:
    rows = []
    for m in MODELS:
        s = a["runs"].get(n, {}).get(m)
        if s:
            ly = s["lyapunov"]
            rows.append([MODEL_NAMES[m], num(ly["initial"], "J"), num(ly["final"], "J"),
                         "yes" if ly["non_increasing"] else f"no (largest rise {ly['max_increase']:.2g} J)",
                         num(s["settling_time"], "s") if s["settling_time"] is not None else "never"])
    return table(["model", "V(0)", "V(end)", "V non-increasing", "settling time"], rows)
