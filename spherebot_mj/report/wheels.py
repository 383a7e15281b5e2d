"""The report's "Can real wheels make the torque?" section: each wheeled scenario's wheels against
their limits, and the momentum bookkeeping of the end state, from the analysis' ``wheels``."""

from __future__ import annotations

from typing import Any

from ..sim.run import MODELS
from .page import MODEL_NAMES, esc, num, table

LEAD = (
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


def html(a: dict[str, Any], n: str, scen: dict[str, Any]) -> str:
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
