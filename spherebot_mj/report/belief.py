"""The validate report's "What the robot believes": for each scenario whose law read the
estimate (``[sensing] state = "estimated"``), its MuJoCo run's claims judged on the truth and as
the robot judges them from its own belief, the gap named in a sentence, how fast it grew and
what the fixes bought. The idealized models read the truth: they are the reference."""

from __future__ import annotations

from typing import Any

from ..checks.belief import sentence
from .page import esc, table

LEAD = ("<p>These robots' laws read no exact state: they read what the built-in estimator believes, "
        "from an IMU in the shell (gyro and accelerometer, with a consumer MEMS part's noise and the "
        "biases each scenario gives), odometry that assumes rolling without slip, and position fixes "
        "from outside where there are any. The claims are judged on the truth, as everywhere in this "
        "report, and here also as the robot itself would judge them from its belief: a robot that "
        "believes it is home stops there. The paper and rolling models read the truth.</p>")


def html(n: str, b: dict[str, Any], se: dict[str, Any]) -> str:
    """The part of scenario ``n``: its belief summary ``b`` (checks.belief.summary) and its
    [sensing] table ``se``."""
    bel, true = b["believed"], b["true"]
    rows = [["distance from the target (m)", f"{true['position_error']:.3g}", f"{bel['position_error']:.3g}"],
            ["line of sight's tilt (deg)", f"{true['los_tilt_deg']:.3g}", f"{bel['los_tilt_deg']:.3g}"],
            ["spin error (rad/s)", f"{true['spin_error']:.3g}", f"{bel['spin_error']:.3g}"]]
    fixes = (f"{b['fixes']} fixes fused (at {se['fix_rate']:g} Hz, {se['fix_noise']:g} m of noise)"
             if se.get("fix_rate") else "no fixes: odometry alone")
    verdict = ("It believes the position claim holds, and it does." if b["believes_position_holds"]
               and b["position_holds"] else
               "<b>It believes the position claim holds; it does not.</b>" if b["believes_position_holds"]
               else "It knows the position claim does not hold." if not b["position_holds"]
               else "It believes the position claim fails, though it holds.")
    return (f"<p>The robot {esc(sentence(b))}. {verdict} The gap was at most {b['max_gap']:.3g} m over "
            f"the run ({b['drift_rate']:.2g} m/s on average); {fixes}. The gyro bias it estimated at the "
            f"end: ({', '.join(f'{v:.2g}' for v in b['final_gyro_bias_estimate'])}) rad/s, against "
            f"({', '.join(f'{v:.2g}' for v in se['gyro_bias'])}) at the start.</p>"
            + table(["final", "true (MuJoCo)", "as the robot believes"], rows))
